#pragma once
// One instance of BipedWalker.fmu: the variables, the FMI 2.0 co-simulation state machine and
// the closed loop (bipedpbc::Simulator) behind them. Member functions throw on misuse (wrong
// state, unknown value reference, NaN, ...); fmi2.cpp turns every exception into fmi2Error with
// a log message, so none crosses the C boundary.
#include <memory>
#include <string>

#include "bipedpbc/simulator.hpp"
#include "fmi2Functions.h"
#include "variables.hpp"

namespace bipedpbc::fmu {

/// The local path of a file URI (file:///p, file://localhost/p or file:/p; %XX escapes decoded).
/// Throws Error for anything else.
std::string path_from_file_uri(const std::string& uri);

/// Sends `message` to the importer's logger (if any), '%' escaped. Never throws.
void emit(const fmi2CallbackFunctions& callbacks, const char* instance, fmi2Status status, const char* category,
          const std::string& message) noexcept;

class Walker {
 public:
  enum class Mode { kInstantiated, kInitialization, kStepComplete, kStepFailed, kTerminated, kError };

  /// Loads the gait from `resource_dir`. Throws Error if it cannot.
  Walker(const char* name, const fmi2CallbackFunctions& callbacks, bool logging, const std::string& resource_dir);
  ~Walker();

  fmi2Status set_debug_logging(bool on, size_t n, const fmi2String categories[]);
  fmi2Status setup_experiment(bool tolerance_defined, double tolerance, double start, bool stop_defined, double stop);
  fmi2Status enter_initialization();
  fmi2Status exit_initialization();
  fmi2Status terminate();
  fmi2Status reset();

  fmi2Status get_real(const fmi2ValueReference vr[], size_t n, fmi2Real value[]);
  fmi2Status get_integer(const fmi2ValueReference vr[], size_t n, fmi2Integer value[]);
  fmi2Status get_boolean(const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]);
  fmi2Status set_real(const fmi2ValueReference vr[], size_t n, const fmi2Real value[]);
  fmi2Status set_integer(const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]);
  fmi2Status set_boolean(const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]);
  /// No String variables: only n = 0 succeeds.
  fmi2Status no_strings(bool get, const fmi2ValueReference vr[], size_t n);

  fmi2Status do_step(double t, double h);
  fmi2Status get_status(fmi2StatusKind kind);  // kinds that are never available (no async steps)
  fmi2Status get_real_status(fmi2StatusKind kind, fmi2Real* value);
  fmi2Status get_boolean_status(fmi2StatusKind kind, fmi2Boolean* value);

  /// Errors are always reported; the other categories when enabled. Never throws.
  void log(fmi2Status status, const char* category, const std::string& message) noexcept;
  /// Logs "fn: what" (or just `what` when it already names an fmi2 function). Never throws.
  void log_error(const char* fn, const char* what) noexcept;

 private:
  struct Run;  // the closed loop, built from the parameters
  void require(const char* what, std::initializer_list<Mode> allowed) const;
  void defaults();
  void build();
  void ensure_built();
  void update_outputs() noexcept;
  void check_settable(const Variable& v, const char* fn) const;
  void log_new_steps(int from) noexcept;

  std::string name_;
  fmi2CallbackFunctions callbacks_;
  bool log_events_ = false;
  Gait gait_;
  Mode mode_ = Mode::kInstantiated;
  double real_[kRealCount] = {};
  int integer_[kIntegerCount] = {};
  bool boolean_[kBooleanCount] = {};
  double start_time_ = 0.0, stop_time_ = 0.0, tolerance_ = kDefaults.rtol;
  bool stop_defined_ = false, terminated_ = false;
  bool dirty_ = true;  // a parameter changed since the last build
  std::unique_ptr<Run> run_;
};

}  // namespace bipedpbc::fmu
