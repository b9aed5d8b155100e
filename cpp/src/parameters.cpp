#include "bipedpbc/parameters.hpp"

#include "file_io.hpp"
#include "mass_check.hpp"

#include <cmath>
#include <sstream>
#include <nlohmann/json.hpp>

#include "bipedpbc/errors.hpp"
#include "bipedpbc/model.hpp"
#include "bipedpbc/random.hpp"

namespace bipedpbc {
namespace {

using nlohmann::json;
constexpr const char* kFormat = "bipedpbc-parameters";
constexpr int kFormatVersion = 1;

double number(const json& j, const std::string& where) {
  if (!j.is_number()) throw Error("parameter " + where + " must be a number, got " + j.dump());
  return j.get<double>();
}

Link read_link(const json& j, const std::string& name) {
  if (!j.is_object()) throw Error("parameter " + name + " must be an object");
  Link l;
  for (const auto& [key, value] : j.items()) {
    if (key == "mass") l.mass = number(value, name + ".mass");
    else if (key == "length") l.length = number(value, name + ".length");
    else if (key == "com") l.com = number(value, name + ".com");
    else if (key == "inertia") l.inertia = number(value, name + ".inertia");
    else throw Error("unknown parameter " + name + "." + key);
  }
  for (const char* key : {"mass", "length", "com", "inertia"})
    if (!j.contains(key)) throw Error("parameter " + name + "." + key + " is missing");
  return l;
}

json write_link(const Link& l) {
  return json{{"mass", l.mass}, {"length", l.length}, {"com", l.com}, {"inertia", l.inertia}};
}

}  // namespace

const char* to_string(Uncertainty u) noexcept {
  switch (u) {
    case Uncertainty::kSigns: return "signs";
    case Uncertainty::kUniform: return "uniform";
  }
  return "unknown";
}

Uncertainty uncertainty_from_string(const std::string& name) {
  if (name == "signs") return Uncertainty::kSigns;
  if (name == "uniform") return Uncertainty::kUniform;
  throw Error("uncertainty distribution must be 'signs' or 'uniform', got '" + name + "'");
}

Parameters Parameters::perturbed(double fraction, std::uint64_t seed, Uncertainty distribution, bool lengths) const {
  if (!std::isfinite(fraction) || fraction < 0 || fraction >= 1)
    throw Error("uncertainty fraction must be in [0, 1), got " + std::to_string(fraction));
  if (distribution != Uncertainty::kSigns && distribution != Uncertainty::kUniform)
    throw Error("uncertainty distribution must be kSigns or kUniform, got " +
                std::to_string(static_cast<int>(distribution)));
  Parameters p = *this;
  SplitMix64 random(seed);
  auto draw = [&]() {
    const double unit = random.uniform();
    return distribution == Uncertainty::kSigns ? (unit < 0.5 ? -1.0 : 1.0) : 2.0 * unit - 1.0;
  };
  double* fields[] = {&p.torso.mass, &p.femur.mass, &p.tibia.mass, &p.torso.inertia, &p.femur.inertia,
                      &p.tibia.inertia, &p.torso.com, &p.femur.com, &p.tibia.com,
                      &p.torso.length, &p.femur.length, &p.tibia.length};
  const int n = lengths ? 12 : 9;
  for (int i = 0; i < n; ++i) *fields[i] *= 1.0 + fraction * draw();
  try {
    p.validate();
  } catch (const Error& e) {
    throw Error(std::string("perturbed parameters are invalid (") + e.what() + ")");
  }
  return p;
}

void Parameters::validate() const {
  if (const ParameterProblem p = check()) {
    std::ostringstream os;
    os << "parameter " << p.field << " = " << p.value << " is invalid: " << p.rule;
    throw Error(os.str());
  }
}

// The throwing constructor of the full library (the embedded core has Model() and init()).
Model::Model(const Parameters& parameters) {
  parameters.validate();
  setup(parameters);
  for (const VecQ& q : {VecQ::Zero().eval(), VecQ::LinSpaced(-0.7, 0.9).eval()})
    detail::require_positive_mass_matrix(mass_matrix(q), "the robot of these parameters");
}

Parameters Parameters::from_json(const std::string& text) {
  return detail::read_document("parameter file", [&] { return read_parameters(text); });
}

Parameters Parameters::read_parameters(const std::string& text) {
  const json j = detail::parse_document(text, "parameter file", kFormat, kFormatVersion);
  Parameters p;
  for (const auto& [key, value] : j.items()) {
    if (key == "description" && !value.is_string()) throw Error("parameter description must be a string");
    if (key == "format" || key == "version" || key == "description") continue;
    if (key == "torso") p.torso = read_link(value, "torso");
    else if (key == "femur") p.femur = read_link(value, "femur");
    else if (key == "tibia") p.tibia = read_link(value, "tibia");
    else if (key == "gravity") p.gravity = number(value, "gravity");
    else if (key == "rotor") {
      if (!value.is_object()) throw Error("parameter rotor must be an object");
      for (const auto& [rk, rv] : value.items()) {
        if (rk == "inertia") p.rotor_inertia = number(rv, "rotor.inertia");
        else if (rk == "gear_ratio") p.gear_ratio = number(rv, "rotor.gear_ratio");
        else throw Error("unknown parameter rotor." + rk);
      }
    } else {
      throw Error("unknown parameter " + key);
    }
  }
  for (const char* key : {"torso", "femur", "tibia", "gravity"})
    if (!j.contains(key)) throw Error(std::string("parameter ") + key + " is missing");
  p.validate();
  return p;
}

Parameters Parameters::load(const std::string& path) {
  return detail::parse_file(path, "parameter file", [](const std::string& text) { return from_json(text); });
}

std::string Parameters::to_json() const {
  const json j{{"format", kFormat},
               {"version", kFormatVersion},
               {"torso", write_link(torso)},
               {"femur", write_link(femur)},
               {"tibia", write_link(tibia)},
               {"gravity", gravity},
               {"rotor", {{"inertia", rotor_inertia}, {"gear_ratio", gear_ratio}}}};
  return j.dump(2) + "\n";
}

void Parameters::save(const std::string& path) const { detail::write_file(path, to_json(), "parameter file"); }

}  // namespace bipedpbc
