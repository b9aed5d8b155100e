// Writes modelDescription.xml of BipedWalker.fmu from the variable table (variables.hpp).
// Usage: bipedpbc_fmu_describe OUT.xml GUID VERSION
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "variables.hpp"

using namespace bipedpbc;
using namespace bipedpbc::fmu;

namespace {

std::string xml(const char* s) {
  std::string out;
  for (; *s; ++s) {
    switch (*s) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += *s;
    }
  }
  return out;
}

// The shortest decimal that reads back as x.
std::string number(double x) {
  char buf[32];
  if (x == static_cast<double>(static_cast<long long>(x)) && std::abs(x) < 1e15) {
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(x));
    return buf;
  }
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  return buf;
}

const char* causality(Causality c) {
  switch (c) {
    case Causality::kParameter: return "parameter";
    case Causality::kInput: return "input";
    case Causality::kOutput: return "output";
  }
  return "";
}

void write_variable(std::ostream& o, const Variable& v) {
  const bool real = v.type == Type::kReal;
  const char* variability = v.causality == Causality::kParameter ? "fixed" : real ? "continuous" : "discrete";
  o << "    <ScalarVariable name=\"" << xml(v.name) << "\" valueReference=\"" << v.ref << "\" causality=\""
    << causality(v.causality) << "\" variability=\"" << variability << "\"";
  if (v.causality == Causality::kOutput) o << " initial=\"calculated\"";
  o << "\n                    description=\"" << xml(v.description) << "\">\n      ";
  const bool with_start = v.causality != Causality::kOutput;
  switch (v.type) {
    case Type::kReal:
      o << "<Real";
      if (*v.unit) o << " unit=\"" << xml(v.unit) << "\"";
      if (with_start) o << " start=\"" << number(v.start) << "\"";
      break;
    case Type::kInteger:
      o << "<Integer";
      if (with_start) o << " start=\"" << static_cast<int>(v.start) << "\"";
      break;
    case Type::kEnumeration:
      o << "<Enumeration declaredType=\"" << v.declared << "\"";
      if (with_start) o << " start=\"" << static_cast<int>(v.start) << "\"";
      break;
    case Type::kBoolean:
      o << "<Boolean";
      if (with_start) o << " start=\"" << (v.start != 0 ? "true" : "false") << "\"";
      break;
  }
  o << "/>\n    </ScalarVariable>\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: " << argv[0] << " OUT.xml GUID VERSION\n";
    return 2;
  }
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"BipedWalker\" guid=\"" << xml(argv[2]) << "\"\n"
    << "  description=\"Planar five-link biped RABBIT walking under an IDA-PBC (or reference) controller; "
       "hybrid simulation with impacts found by CVODE root-finding\"\n"
    << "  author=\"bipedpbc\" version=\"" << xml(argv[3]) << "\" generationTool=\"bipedpbc " << xml(argv[3])
    << "\"\n  variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">\n"
    << "  <CoSimulation modelIdentifier=\"BipedWalker\" needsExecutionTool=\"false\"\n"
    << "    canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\"\n"
    << "    maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\"\n"
    << "    canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\"\n"
    << "    canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\"/>\n"
    << "  <UnitDefinitions>\n"
    << "    <Unit name=\"m\"><BaseUnit m=\"1\"/></Unit>\n"
    << "    <Unit name=\"s\"><BaseUnit s=\"1\"/></Unit>\n"
    << "    <Unit name=\"rad\"><BaseUnit rad=\"1\"/></Unit>\n"
    << "    <Unit name=\"rad/s\"><BaseUnit s=\"-1\" rad=\"1\"/></Unit>\n"
    << "    <Unit name=\"N.m\"><BaseUnit kg=\"1\" m=\"2\" s=\"-2\"/></Unit>\n"
    << "  </UnitDefinitions>\n"
    << "  <TypeDefinitions>\n";
  const char* types[] = {"Controller", "Distribution", "Velocity", "Outcome"};
  for (const char* t : types) {
    o << "    <SimpleType name=\"" << t << "\">\n      <Enumeration>\n";
    if (std::string(t) == "Controller") {
      int value = kFirstController;
      for (const ControllerSpec& law : controller_registry())
        o << "        <Item name=\"" << fmi_name(law.name) << "\" value=\"" << value++ << "\" description=\""
          << xml(law.summary.c_str()) << "\"/>\n";
    }
    for (const EnumItem& e : kEnumItems)
      if (std::string(e.type) == t)
        o << "        <Item name=\"" << e.name << "\" value=\"" << e.value << "\" description=\"" << xml(e.description)
          << "\"/>\n";
    o << "      </Enumeration>\n    </SimpleType>\n";
  }
  o << "  </TypeDefinitions>\n"
    << "  <LogCategories>\n"
    << "    <Category name=\"logStatusError\" description=\"errors (always reported)\"/>\n"
    << "    <Category name=\"logStatusDiscard\" description=\"why a step was discarded: fall, end of the run\"/>\n"
    << "    <Category name=\"logEvents\" description=\"impacts\"/>\n"
    << "    <Category name=\"logAll\" description=\"all of the above\"/>\n"
    << "  </LogCategories>\n"
    << "  <DefaultExperiment startTime=\"0\" stopTime=\"10\" tolerance=\"" << number(kDefaults.rtol)
    << "\" stepSize=\"" << number(kDefaults.control_period) << "\"/>\n"
    << "  <ModelVariables>\n";
  for (std::size_t i = 0; i < kVariableCount; ++i) {
    o << "    <!-- index " << i + 1 << " -->\n";
    write_variable(o, kVariables[i]);
  }
  o << "  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n";
  for (std::size_t i = 0; i < kVariableCount; ++i)
    if (kVariables[i].causality == Causality::kOutput) o << "      <Unknown index=\"" << i + 1 << "\"/>\n";
  o << "    </Outputs>\n    <InitialUnknowns>\n";
  for (std::size_t i = 0; i < kVariableCount; ++i)
    if (kVariables[i].causality == Causality::kOutput) o << "      <Unknown index=\"" << i + 1 << "\"/>\n";
  o << "    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n";

  std::ofstream out(argv[1]);
  out << o.str();
  if (!out) {
    std::cerr << "cannot write " << argv[1] << "\n";
    return 1;
  }
  return 0;
}
