// The FMI 2.0 co-simulation C API of BipedWalker.fmu. Every function looks its handle up in a
// registry of live instances (so NULL, foreign, freed or stale handles are refused, never
// dereferenced) and catches every exception: misuse becomes fmi2Error with a log message.
#include <chrono>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <random>
#include <unordered_map>

#include "walker.hpp"

#ifndef BIPEDPBC_FMU_GUID
#error "BIPEDPBC_FMU_GUID must be defined (the guid of modelDescription.xml)"
#endif

using bipedpbc::fmu::Walker;

namespace {

// A handle is not the instance's address: the allocator hands a freed address to the next
// instance, and a stale handle would then reach (and fmi2FreeInstance destroy) that one. Handles
// are ids from a 64-bit counter that starts at a random value: never reused in the process, and
// a foreign pointer or a guessed value is practically never live. (Against mistakes, not malice:
// code in the process can corrupt anything anyway.)
static_assert(sizeof(fmi2Component) >= sizeof(std::uint64_t), "handles are 64-bit ids");
struct Registry {
  std::mutex mutex;
  std::unordered_map<fmi2Component, Walker*> live;
  std::uint64_t next = random_start();

  static std::uint64_t random_start() noexcept {
    try {
      std::random_device rd;
      return (std::uint64_t{rd()} << 32) ^ rd();
    } catch (...) {  // no entropy source: the clock still differs between processes
      return static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
    }
  }
};
Registry& registry() {
  static Registry r;
  return r;
}

// The live instance of handle c, or nullptr; with erase, it is also unregistered (the caller
// then owns it).
Walker* lookup(fmi2Component c, bool erase = false) noexcept {
  if (!c) return nullptr;
  try {
    Registry& r = registry();
    std::lock_guard<std::mutex> lock(r.mutex);
    const auto it = r.live.find(c);
    if (it == r.live.end()) return nullptr;
    Walker* w = it->second;
    if (erase) r.live.erase(it);
    return w;
  } catch (...) {
    return nullptr;
  }
}

// Runs body(walker) for a live instance; exceptions become fmi2Error with a log message.
template <class Body>
fmi2Status call(fmi2Component c, const char* fn, Body&& body) noexcept {
  Walker* w = lookup(c);
  if (!w) return fmi2Error;  // no instance: nobody to log to
  try {
    return body(*w);
  } catch (const std::exception& e) {
    w->log_error(fn, e.what());
  } catch (...) {
    w->log_error(fn, "unknown exception");
  }
  return fmi2Error;
}

fmi2Status unsupported(fmi2Component c, const char* fn, const char* why) noexcept {
  return call(c, fn, [&](Walker& w) {
    w.log(fmi2Error, "logStatusError", std::string(fn) + ": " + why);
    return fmi2Error;
  });
}

}  // namespace

extern "C" {

FMI2_Export const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_Export const char* fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                                          fmi2Boolean /*visible*/, fmi2Boolean loggingOn) {
  if (!functions) return nullptr;
  const char* name = instanceName ? instanceName : "";
  auto fail = [&](const char* why, const char* detail = "") noexcept -> fmi2Component {
    try {
      bipedpbc::fmu::emit(*functions, name, fmi2Error, "logStatusError",
                          std::string("fmi2Instantiate: ") + why + detail);
    } catch (...) {
    }
    return nullptr;
  };
  try {
    if (!*name) return fail("instanceName must be a non-empty string");
    if (fmuType != fmi2CoSimulation) return fail("BipedWalker is a co-simulation FMU only");
    if (!fmuGUID || std::strcmp(fmuGUID, BIPEDPBC_FMU_GUID) != 0)
      return fail("the GUID does not match this FMU's ", BIPEDPBC_FMU_GUID);
    if (!fmuResourceLocation) return fail("fmuResourceLocation is NULL");
    auto w = std::make_unique<Walker>(name, *functions, loggingOn != fmi2False,
                                      bipedpbc::fmu::path_from_file_uri(fmuResourceLocation));
    Registry& r = registry();
    std::lock_guard<std::mutex> lock(r.mutex);
    fmi2Component handle;
    do handle = reinterpret_cast<fmi2Component>(static_cast<std::uintptr_t>(++r.next));
    while (!handle);  // 0 would be NULL, the failure value
    r.live.emplace(handle, w.get());  // if this throws, w still owns the instance
    w.release();
    return handle;
  } catch (const std::exception& e) {
    return fail(e.what());
  } catch (...) {
    return fail("unknown exception");
  }
}

FMI2_Export void fmi2FreeInstance(fmi2Component c) { delete lookup(c, /*erase=*/true); }

FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                           const fmi2String categories[]) {
  return call(c, "fmi2SetDebugLogging",
              [&](Walker& w) { return w.set_debug_logging(loggingOn != fmi2False, nCategories, categories); });
}

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
  return call(c, "fmi2SetupExperiment", [&](Walker& w) {
    return w.setup_experiment(toleranceDefined != fmi2False, tolerance, startTime, stopTimeDefined != fmi2False,
                              stopTime);
  });
}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  return call(c, "fmi2EnterInitializationMode", [](Walker& w) { return w.enter_initialization(); });
}
FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  return call(c, "fmi2ExitInitializationMode", [](Walker& w) { return w.exit_initialization(); });
}
FMI2_Export fmi2Status fmi2Terminate(fmi2Component c) {
  return call(c, "fmi2Terminate", [](Walker& w) { return w.terminate(); });
}
FMI2_Export fmi2Status fmi2Reset(fmi2Component c) {
  return call(c, "fmi2Reset", [](Walker& w) { return w.reset(); });
}

FMI2_Export fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
  return call(c, "fmi2GetReal", [&](Walker& w) { return w.get_real(vr, nvr, value); });
}
FMI2_Export fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Integer value[]) {
  return call(c, "fmi2GetInteger", [&](Walker& w) { return w.get_integer(vr, nvr, value); });
}
FMI2_Export fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Boolean value[]) {
  return call(c, "fmi2GetBoolean", [&](Walker& w) { return w.get_boolean(vr, nvr, value); });
}
FMI2_Export fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     fmi2String /*value*/[]) {
  return call(c, "fmi2GetString", [&](Walker& w) { return w.no_strings(true, vr, nvr); });
}
FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2Real value[]) {
  return call(c, "fmi2SetReal", [&](Walker& w) { return w.set_real(vr, nvr, value); });
}
FMI2_Export fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Integer value[]) {
  return call(c, "fmi2SetInteger", [&](Walker& w) { return w.set_integer(vr, nvr, value); });
}
FMI2_Export fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Boolean value[]) {
  return call(c, "fmi2SetBoolean", [&](Walker& w) { return w.set_boolean(vr, nvr, value); });
}
FMI2_Export fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     const fmi2String /*value*/[]) {
  return call(c, "fmi2SetString", [&](Walker& w) { return w.no_strings(false, vr, nvr); });
}

// FMU state: a snapshot would need the simulator's private state (canGetAndSetFMUstate="false").
FMI2_Export fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate*) {
  return unsupported(c, "fmi2GetFMUstate", "not supported (canGetAndSetFMUstate=\"false\")");
}
FMI2_Export fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate) {
  return unsupported(c, "fmi2SetFMUstate", "not supported (canGetAndSetFMUstate=\"false\")");
}
FMI2_Export fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate*) {
  return unsupported(c, "fmi2FreeFMUstate", "not supported (canGetAndSetFMUstate=\"false\")");
}
FMI2_Export fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate, size_t*) {
  return unsupported(c, "fmi2SerializedFMUstateSize", "not supported (canSerializeFMUstate=\"false\")");
}
FMI2_Export fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate, fmi2Byte[], size_t) {
  return unsupported(c, "fmi2SerializeFMUstate", "not supported (canSerializeFMUstate=\"false\")");
}
FMI2_Export fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte[], size_t, fmi2FMUstate*) {
  return unsupported(c, "fmi2DeSerializeFMUstate", "not supported (canSerializeFMUstate=\"false\")");
}
FMI2_Export fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference[], size_t,
                                                    const fmi2ValueReference[], size_t, const fmi2Real[],
                                                    fmi2Real[]) {
  return unsupported(c, "fmi2GetDirectionalDerivative", "not supported (providesDirectionalDerivative=\"false\")");
}
FMI2_Export fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t,
                                                   const fmi2Integer[], const fmi2Real[]) {
  return unsupported(c, "fmi2SetRealInputDerivatives", "not supported (canInterpolateInputs=\"false\")");
}
FMI2_Export fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t,
                                                    const fmi2Integer[], fmi2Real[]) {
  return unsupported(c, "fmi2GetRealOutputDerivatives", "not supported (maxOutputDerivativeOrder=\"0\")");
}

FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize, fmi2Boolean /*noSetFMUStatePriorToCurrentPoint*/) {
  return call(c, "fmi2DoStep", [&](Walker& w) { return w.do_step(currentCommunicationPoint, communicationStepSize); });
}
FMI2_Export fmi2Status fmi2CancelStep(fmi2Component c) {
  return unsupported(c, "fmi2CancelStep", "no asynchronous steps to cancel (canRunAsynchronuously=\"false\")");
}

FMI2_Export fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
  return call(c, "fmi2GetStatus", [&](Walker& w) {
    if (!value) throw bipedpbc::Error("fmi2GetStatus: NULL value");
    return w.get_status(s);
  });
}
FMI2_Export fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
  return call(c, "fmi2GetRealStatus", [&](Walker& w) { return w.get_real_status(s, value); });
}
FMI2_Export fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
  return call(c, "fmi2GetIntegerStatus", [&](Walker& w) {
    if (!value) throw bipedpbc::Error("fmi2GetIntegerStatus: NULL value");
    return w.get_status(s);
  });
}
FMI2_Export fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
  return call(c, "fmi2GetBooleanStatus", [&](Walker& w) { return w.get_boolean_status(s, value); });
}
FMI2_Export fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
  return call(c, "fmi2GetStringStatus", [&](Walker& w) {
    if (!value) throw bipedpbc::Error("fmi2GetStringStatus: NULL value");
    return w.get_status(s);
  });
}

}  // extern "C"
