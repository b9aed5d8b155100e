#include "walker.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <utility>

#include "bipedpbc/setup.hpp"

#ifndef BIPEDPBC_FMU_GAIT
#error "BIPEDPBC_FMU_GAIT (the gait file name in resources/) must be defined"
#endif

namespace bipedpbc::fmu {
namespace {

// Communication points closer than this (relative to max(1, |t|)) are the same instant: the
// importer's sum t + h and our sample instants k * period differ in the last bits.
constexpr double kTimeTolerance = 1e-9;
// fmi2SetupExperiment's tolerance (CVODE's rtol = atol). CVODE gives up ("too much accuracy
// requested") once unit round-off times the weighted state norm exceeds 1; with rtol = atol
// that product is below 2.2e-16 / tolerance, so 1e-15 keeps it under 1/4 (1e-16 fails within
// 2 ms). Above 1e-2 it is no simulation any more.
constexpr double kMinTolerance = 1e-15, kMaxTolerance = 1e-2;
constexpr int kMaxStepsLimit = 100000;  // the simulator reserves one record per step up front

const char* to_string(Walker::Mode m) {
  switch (m) {
    case Walker::Mode::kInstantiated: return "instantiated";
    case Walker::Mode::kInitialization: return "initialization mode";
    case Walker::Mode::kStepComplete: return "step complete";
    case Walker::Mode::kStepFailed: return "step failed (terminated)";
    case Walker::Mode::kTerminated: return "terminated";
    case Walker::Mode::kError: return "error";
  }
  return "?";
}

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

double time_tolerance(double t) { return kTimeTolerance * std::max(1.0, std::abs(t)); }

// The instants do_step snaps step ends to: the control instants, or the output grid under
// continuous control.
double sample_grid(const SimulationOptions& opt) {
  return opt.control_period > 0 ? opt.control_period : opt.output_period;
}

// Times within time_tolerance(t) are one instant, so once it reaches half the grid two control
// instants are one and hold intervals would merge (at 1e17 even t + 1 ms == t): refuse such
// times rather than run a different sampling than bp.simulate's.
void check_resolution(double t, double start, double grid) {
  if (time_tolerance(t) < grid / 2) return;
  throw Error("time " + num(t) + " s (startTime " + num(start) + " s) is too large for the sample grid of " +
              num(grid) + " s: communication points are resolved to 1e-9 max(1, |t|), which must stay below " +
              "half the grid, so |t| < " + num(grid / 2 / kTimeTolerance) + " s");
}

// Per base type: value reference -> variable.
struct Lookup {
  const Variable* real[kRealCount] = {};
  const Variable* integer[kIntegerCount] = {};
  const Variable* boolean[kBooleanCount] = {};
};
const Lookup& table() {
  static const Lookup t = [] {
    Lookup l;
    for (const Variable& v : kVariables) {
      if (v.type == Type::kReal) l.real[v.ref] = &v;
      else if (v.type == Type::kBoolean) l.boolean[v.ref] = &v;
      else l.integer[v.ref] = &v;
    }
    return l;
  }();
  return t;
}

const Variable& variable(Type base, unsigned ref, const char* fn) {
  const Lookup& t = table();
  const Variable* v = nullptr;
  if (base == Type::kReal && ref < kRealCount) v = t.real[ref];
  if (base == Type::kInteger && ref < kIntegerCount) v = t.integer[ref];
  if (base == Type::kBoolean && ref < kBooleanCount) v = t.boolean[ref];
  if (!v) {
    const char* kind = base == Type::kReal ? "Real" : base == Type::kInteger ? "Integer" : "Boolean";
    throw Error(std::string(fn) + ": unknown " + kind + " value reference " + std::to_string(ref));
  }
  return *v;
}

void check_arrays(const void* vr, const void* value, size_t n, const char* fn) {
  if (n > 0 && (!vr || !value)) throw Error(std::string(fn) + ": NULL array with nvr = " + std::to_string(n));
}

// The law of the `controller` enumeration value, with its gains from the parameters named
// <law>.<gain> (value times I) and <law>.omega (its tuning rate); the rest at their defaults.
std::unique_ptr<Controller> build_controller(int kind, const Model& model, const Gait& gait, const double* real) {
  const ControllerSpec& spec = controller_registry().at(static_cast<size_t>(kind - kFirstController));
  const std::string prefix = fmi_name(spec.name) + ".";
  double rate = kDefaultRate;
  for (const Variable& v : kVariables)
    if (v.type == Type::kReal && prefix + "omega" == v.name) rate = real[v.ref];
  Gains gains = spec.gains_at(gait, rate);
  for (const Variable& v : kVariables) {
    const std::string name = v.name;
    if (v.type == Type::kReal && name.compare(0, prefix.size(), prefix) == 0 && gains.count(name.substr(prefix.size())))
      gains[name.substr(prefix.size())] = real[v.ref] * MatU::Identity();
  }
  return spec.make(model, gait, gains);
}

}  // namespace

std::string path_from_file_uri(const std::string& uri) {
  std::string scheme = uri.substr(0, 5);
  for (char& ch : scheme) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (scheme != "file:") throw Error("fmuResourceLocation is not a file URI: '" + uri + "'");
  std::string rest = uri.substr(5);
  if (rest.compare(0, 2, "//") == 0) {  // with an authority: empty or localhost only
    rest.erase(0, 2);
    if (rest.compare(0, 9, "localhost") == 0) rest.erase(0, 9);
    if (rest.empty() || rest[0] != '/') throw Error("fmuResourceLocation names a remote host: '" + uri + "'");
  }
  if (rest.empty() || rest[0] != '/') throw Error("fmuResourceLocation is not an absolute file URI: '" + uri + "'");
  std::string path;
  for (size_t i = 0; i < rest.size(); ++i) {
    if (rest[i] != '%') {
      path += rest[i];
      continue;
    }
    auto hex = [&](size_t k) -> int {
      if (k >= rest.size()) return -1;
      const char ch = rest[k];
      if (ch >= '0' && ch <= '9') return ch - '0';
      if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
      if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
      return -1;
    };
    const int hi = hex(i + 1), lo = hex(i + 2);
    if (hi < 0 || lo < 0) throw Error("fmuResourceLocation has a bad %-escape: '" + uri + "'");
    path += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
#ifdef _WIN32
  if (path.size() >= 3 && path[2] == ':') path.erase(0, 1);  // /C:/dir -> C:/dir
#endif
  return path;
}

void emit(const fmi2CallbackFunctions& callbacks, const char* instance, fmi2Status status, const char* category,
          const std::string& message) noexcept {
  if (!callbacks.logger) return;
  try {
    // The message is a printf format for the importer: escape '%'.
    std::string text;
    for (char ch : message) {
      text += ch;
      if (ch == '%') text += '%';
    }
    callbacks.logger(callbacks.componentEnvironment, instance, status, category, text.c_str());
  } catch (...) {
  }
}

struct Walker::Run {
  explicit Run(const Parameters& p) : plant(p) {}
  Model plant;
  std::unique_ptr<Controller> controller;
  std::unique_ptr<Simulator> sim;
};

Walker::Walker(const char* name, const fmi2CallbackFunctions& callbacks, bool logging, const std::string& resource_dir)
    : name_(name), callbacks_(callbacks), log_events_(logging) {
  std::string dir = resource_dir;
  if (!dir.empty() && dir.back() != '/') dir += '/';
  gait_ = Gait::load(dir + BIPEDPBC_FMU_GAIT);
  defaults();
}

Walker::~Walker() = default;

void Walker::defaults() {
  for (const Variable& v : kVariables) {
    if (v.type == Type::kReal) real_[v.ref] = v.start;
    else if (v.type == Type::kBoolean) boolean_[v.ref] = v.start != 0;
    else integer_[v.ref] = static_cast<int>(v.start);
  }
  start_time_ = stop_time_ = 0.0;
  tolerance_ = kDefaults.rtol;
  stop_defined_ = terminated_ = false;
  dirty_ = true;
  run_.reset();
}

void Walker::log(fmi2Status status, const char* category, const std::string& message) noexcept {
  if (status == fmi2OK && !log_events_) return;
  emit(callbacks_, name_.c_str(), status, category, message);
}

void Walker::log_error(const char* fn, const char* what) noexcept {
  try {
    log(fmi2Error, "logStatusError", std::strncmp(what, "fmi2", 4) == 0 ? std::string(what) : std::string(fn) + ": " + what);
  } catch (...) {
  }
}

void Walker::require(const char* what, std::initializer_list<Mode> allowed) const {
  for (Mode m : allowed)
    if (m == mode_) return;
  throw Error(std::string(what) + ": not allowed in state '" + to_string(mode_) + "'");
}

fmi2Status Walker::set_debug_logging(bool on, size_t n, const fmi2String categories[]) {
  if (n > 0 && !categories) throw Error("fmi2SetDebugLogging: NULL categories with nCategories > 0");
  bool events = n == 0;
  for (size_t i = 0; i < n; ++i) {
    const std::string c = categories[i] ? categories[i] : "";
    if (c == "logEvents" || c == "logAll") events = true;
    else if (c != "logStatusError" && c != "logStatusDiscard")  // always reported
      throw Error("fmi2SetDebugLogging: unknown log category '" + c + "'");
  }
  if (events) log_events_ = on;
  return fmi2OK;
}

fmi2Status Walker::setup_experiment(bool tolerance_defined, double tolerance, double start, bool stop_defined,
                                    double stop) {
  require("fmi2SetupExperiment", {Mode::kInstantiated});
  if (!std::isfinite(start)) throw Error("fmi2SetupExperiment: startTime is not finite");
  if (tolerance_defined && !(tolerance >= kMinTolerance && tolerance <= kMaxTolerance))  // NaN too
    throw Error("fmi2SetupExperiment: tolerance " + num(tolerance) + " is outside [" + num(kMinTolerance) + ", " +
                num(kMaxTolerance) + "] (CVODE's rtol = atol)");
  if (stop_defined && !(std::isfinite(stop) && stop >= start))
    throw Error("fmi2SetupExperiment: stopTime must be >= startTime, got " + num(stop));
  start_time_ = start;
  stop_defined_ = stop_defined;
  stop_time_ = stop;
  // The CVODE tolerances (relative and absolute), as bp.simulate(rtol=tol, atol=tol).
  tolerance_ = tolerance_defined ? tolerance : kDefaults.rtol;
  dirty_ = true;
  return fmi2OK;
}

fmi2Status Walker::enter_initialization() {
  require("fmi2EnterInitializationMode", {Mode::kInstantiated});
  mode_ = Mode::kInitialization;
  return fmi2OK;
}

fmi2Status Walker::exit_initialization() {
  require("fmi2ExitInitializationMode", {Mode::kInitialization});
  ensure_built();  // on failure the FMU stays in initialization mode: fix the parameters, retry
  mode_ = Mode::kStepComplete;
  return fmi2OK;
}

fmi2Status Walker::terminate() {
  require("fmi2Terminate", {Mode::kStepComplete, Mode::kStepFailed, Mode::kError});
  mode_ = Mode::kTerminated;
  return fmi2OK;
}

fmi2Status Walker::reset() {
  defaults();
  mode_ = Mode::kInstantiated;
  return fmi2OK;
}

void Walker::ensure_built() {
  if (dirty_ || !run_) build();
}

void Walker::build() {
  run_.reset();
  auto run = std::make_unique<Run>(gait_.parameters);
  const Model model(gait_.parameters.perturbed(real_[kUncertainty], static_cast<std::uint64_t>(integer_[kSeed]),
                                               static_cast<Uncertainty>(integer_[kDistribution])));
  run->controller = build_controller(integer_[kController], model, gait_, real_);

  SimulationOptions opt;
  opt.control_period = real_[kControlPeriod];
  opt.steps = integer_[kMaxSteps];
  opt.rtol = opt.atol = tolerance_;
  opt.unilateral_contact = boolean_[kUnilateralContact];
  opt.record = false;  // the importer records what it needs
  opt.enforce_friction = real_[kMu] > 0;
  if (opt.enforce_friction) opt.friction = real_[kMu];
  opt.actuators = ActuatorOptions{real_[kTorqueLimit], real_[kRateLimit], real_[kMotorTimeConstant]};
  opt.sensing.encoder_resolution = real_[kEncoderResolution];
  opt.sensing.noise_std = real_[kNoiseStd];
  opt.sensing.noise_seed = static_cast<unsigned long long>(integer_[kNoiseSeed]);
  opt.sensing.delay_samples = integer_[kDelaySamples];
  opt.sensing.velocity = static_cast<VelocitySource>(integer_[kVelocity]);
  opt.sensing.velocity_cutoff = real_[kVelocityCutoff];
  if (real_[kMu] < 0) throw Error("mu must be >= 0 (0: friction not enforced), got " + num(real_[kMu]));
  // As the command line's --velocity-scale: the start moves forward, at a positive fraction of the orbit's speed.
  if (!(real_[kVelocityScale] > 0))
    throw Error("velocity_scale must be positive (the start's velocity is velocity_scale times the orbit's), got " +
                num(real_[kVelocityScale]));
  run->sim = std::make_unique<Simulator>(run->plant, *run->controller, opt);
  check_resolution(start_time_, start_time_, sample_grid(opt));
  VecU q_offset;
  for (int i = 0; i < kActuated; ++i) q_offset[i] = real_[kQOffset + i];
  const State start = off_orbit_state(run->plant, gait_, q_offset, real_[kVelocityScale]);
  run->sim->reset(start.q, start.dq);

  run_ = std::move(run);
  dirty_ = false;
  terminated_ = false;
  update_outputs();
}

void Walker::update_outputs() noexcept {
  if (!run_) return;
  const Simulator& sim = *run_->sim;
  const VecQ& q = sim.q();
  const VecQ& dq = sim.dq();
  for (int i = 0; i < kDof; ++i) {
    real_[kQ + i] = q[i];
    real_[kDq + i] = dq[i];
  }
  for (int i = 0; i < kActuated; ++i) real_[kU + i] = sim.u()[i];
  real_[kTheta] = run_->plant.theta(q);
  ControlOutput now;  // the Lyapunov value at the current state, between samples too
  if (run_->controller->compute(q, dq, now) == Status::kOk) real_[kLyapunov] = now.lyapunov;
  const int steps = sim.steps_completed();
  integer_[kStepCount] = steps;
  real_[kLastPeriod] = steps > 0 ? sim.steps().back().period : 0.0;
  real_[kLastLength] = steps > 0 ? sim.steps().back().length : 0.0;
  const Vec2 hip = run_->plant.hip(q);
  real_[kHipX] = sim.stance_foot_x() + hip.x();
  real_[kHipZ] = hip.y();
  const Outcome o = sim.outcome();
  integer_[kOutcome] = static_cast<int>(o);
  boolean_[kFallen] = o == Outcome::kFell || o == Outcome::kInvalidImpact;
  real_[kPeakTorque] = sim.stats().peak_torque;
  real_[kPeakFriction] = sim.stats().peak_friction_ratio;
  real_[kSaturatedFraction] = sim.stats().saturated_fraction();
}

void Walker::log_new_steps(int from) noexcept {
  if (!log_events_ || !run_) return;
  const auto& steps = run_->sim->steps();
  for (size_t i = static_cast<size_t>(from); i < steps.size(); ++i) {
    const StepRecord& r = steps[i];
    char buf[200];
    std::snprintf(buf, sizeof buf, "impact %d at t = %.6f s: period %.6f s, length %.6f m, lyapunov %.3e", r.index,
                  start_time_ + r.t_impact, r.period, r.length, r.lyapunov_after);
    log(fmi2OK, "logEvents", buf);
  }
}

fmi2Status Walker::do_step(double t, double h) {
  require("fmi2DoStep", {Mode::kStepComplete});
  if (!std::isfinite(t) || !std::isfinite(h)) throw Error("fmi2DoStep: the communication point or step is not finite");
  if (!(h > 0)) throw Error("fmi2DoStep: communicationStepSize must be positive, got " + num(h));
  Simulator& sim = *run_->sim;
  const double now = start_time_ + sim.time();
  const double tol = time_tolerance(now);
  if (std::abs(t - now) > tol)
    throw Error("fmi2DoStep: currentCommunicationPoint " + num(t) + " is not the FMU's time " + num(now));
  if (stop_defined_ && t + h > stop_time_ + tol)
    throw Error("fmi2DoStep: the step ends at " + num(t + h) + ", after stopTime " + num(stop_time_));
  const double grid = sample_grid(sim.options());
  check_resolution(t + h, start_time_, grid);  // build() checked the start; a long run may outgrow it
  double target = t + h - start_time_;
  // Land exactly on a sample instant when the importer means one, so 1 ms steps reproduce the
  // library's own run bit for bit.
  const double k = std::round(target / grid);
  if (std::abs(target - k * grid) <= tol) target = k * grid;
  // A step that t + h absorbs, or that ends within the tolerance of now, would return fmi2OK
  // without time moving: the importer would believe in time the FMU never simulated.
  if (!(t + h > t && target > sim.time()))
    throw Error("fmi2DoStep: the step of " + num(h) + " s from t = " + num(t) + " s (startTime " + num(start_time_) +
                " s) does not advance the FMU's time, resolved to " + num(tol) + " s there");

  VecU tau;
  for (int i = 0; i < kActuated; ++i) tau[i] = real_[kTau + i];
  sim.set_disturbance(tau);
  const int steps_before = sim.steps_completed();
  const Outcome outcome = sim.advance_to(target);
  update_outputs();
  log_new_steps(steps_before);
  const std::string at = " at t = " + num(start_time_ + sim.time()) + " s";
  switch (outcome) {
    case Outcome::kRunning: return fmi2OK;
    case Outcome::kCompleted:
    case Outcome::kFell:
    case Outcome::kInvalidImpact:
      // The run is over: FMI's way to say so is fmi2Discard with fmi2Terminated true.
      mode_ = Mode::kStepFailed;
      terminated_ = true;
      log(fmi2Discard, "logStatusDiscard", std::string(bipedpbc::to_string(outcome)) + ": " + sim.reason() + at);
      return fmi2Discard;
    case Outcome::kSolverFailure: break;
  }
  mode_ = Mode::kError;
  log(fmi2Error, "logStatusError", "solver failure: " + sim.reason() + at);
  return fmi2Error;
}

fmi2Status Walker::get_status(fmi2StatusKind kind) {
  require("fmi2GetStatus", {Mode::kStepComplete, Mode::kStepFailed, Mode::kTerminated});
  if (kind < fmi2DoStepStatus || kind > fmi2Terminated) throw Error("fmi2Get*Status: unknown status kind");
  return fmi2Discard;  // no asynchronous steps: the status is not available
}

fmi2Status Walker::get_real_status(fmi2StatusKind kind, fmi2Real* value) {
  if (!value) throw Error("fmi2GetRealStatus: NULL value");
  if (kind != fmi2LastSuccessfulTime) return get_status(kind);
  require("fmi2GetRealStatus", {Mode::kStepComplete, Mode::kStepFailed, Mode::kTerminated});
  *value = start_time_ + run_->sim->time();
  return fmi2OK;
}

fmi2Status Walker::get_boolean_status(fmi2StatusKind kind, fmi2Boolean* value) {
  if (!value) throw Error("fmi2GetBooleanStatus: NULL value");
  if (kind != fmi2Terminated) return get_status(kind);
  require("fmi2GetBooleanStatus", {Mode::kStepComplete, Mode::kStepFailed, Mode::kTerminated});
  *value = terminated_ ? fmi2True : fmi2False;
  return fmi2OK;
}

// ---- get / set -------------------------------------------------------------------------------

namespace {
constexpr std::initializer_list<Walker::Mode> kGettable = {
    Walker::Mode::kInitialization, Walker::Mode::kStepComplete, Walker::Mode::kStepFailed,
    Walker::Mode::kTerminated, Walker::Mode::kError};
constexpr std::initializer_list<Walker::Mode> kSettable = {
    Walker::Mode::kInstantiated, Walker::Mode::kInitialization, Walker::Mode::kStepComplete};

bool any_output(Type base, const fmi2ValueReference vr[], size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (variable(base, vr[i], "fmi2Get").causality == Causality::kOutput) return true;
  return false;
}
}  // namespace

void Walker::check_settable(const Variable& v, const char* fn) const {
  if (v.causality == Causality::kOutput) throw Error(std::string(fn) + ": '" + v.name + "' is an output");
  if (v.causality == Causality::kParameter && mode_ == Mode::kStepComplete)
    throw Error(std::string(fn) + ": the fixed parameter '" + v.name + "' cannot change after initialization");
}

fmi2Status Walker::get_real(const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
  require("fmi2GetReal", kGettable);
  check_arrays(vr, value, n, "fmi2GetReal");
  // Outputs during initialization: the closed loop at t = start from the current parameters.
  if (mode_ == Mode::kInitialization && any_output(Type::kReal, vr, n)) ensure_built();
  for (size_t i = 0; i < n; ++i) value[i] = real_[variable(Type::kReal, vr[i], "fmi2GetReal").ref];
  return fmi2OK;
}

fmi2Status Walker::get_integer(const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
  require("fmi2GetInteger", kGettable);
  check_arrays(vr, value, n, "fmi2GetInteger");
  if (mode_ == Mode::kInitialization && any_output(Type::kInteger, vr, n)) ensure_built();
  for (size_t i = 0; i < n; ++i) value[i] = integer_[variable(Type::kInteger, vr[i], "fmi2GetInteger").ref];
  return fmi2OK;
}

fmi2Status Walker::get_boolean(const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
  require("fmi2GetBoolean", kGettable);
  check_arrays(vr, value, n, "fmi2GetBoolean");
  if (mode_ == Mode::kInitialization && any_output(Type::kBoolean, vr, n)) ensure_built();
  for (size_t i = 0; i < n; ++i)
    value[i] = boolean_[variable(Type::kBoolean, vr[i], "fmi2GetBoolean").ref] ? fmi2True : fmi2False;
  return fmi2OK;
}

// Setters check every element before changing any, so a rejected call changes nothing.
fmi2Status Walker::set_real(const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
  require("fmi2SetReal", kSettable);
  check_arrays(vr, value, n, "fmi2SetReal");
  for (size_t i = 0; i < n; ++i) {
    const Variable& v = variable(Type::kReal, vr[i], "fmi2SetReal");
    check_settable(v, "fmi2SetReal");
    if (!std::isfinite(value[i])) throw Error(std::string("fmi2SetReal: '") + v.name + "' must be finite, got " + num(value[i]));
  }
  for (size_t i = 0; i < n; ++i) {
    real_[vr[i]] = value[i];
    if (table().real[vr[i]]->causality == Causality::kParameter) dirty_ = true;
  }
  return fmi2OK;
}

fmi2Status Walker::set_integer(const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
  require("fmi2SetInteger", kSettable);
  check_arrays(vr, value, n, "fmi2SetInteger");
  for (size_t i = 0; i < n; ++i) {
    const Variable& v = variable(Type::kInteger, vr[i], "fmi2SetInteger");
    check_settable(v, "fmi2SetInteger");
    const int x = value[i];
    const int laws = static_cast<int>(controller_registry().size());
    const bool ok = v.ref == kController     ? (x >= kFirstController && x < kFirstController + laws)
                    : v.ref == kDistribution ? (x == kSigns || x == kUniform)
                    : v.ref == kSeed         ? x >= 0
                    : v.ref == kMaxSteps     ? (x >= 1 && x <= kMaxStepsLimit)
                    : v.ref == kNoiseSeed    ? x >= 0
                    : v.ref == kDelaySamples ? (x >= 0 && x <= kMaxDelaySamples)
                    : v.ref == kVelocity     ? (x >= 0 && x <= static_cast<int>(VelocitySource::kFiltered))
                                             : true;
    if (!ok) throw Error(std::string("fmi2SetInteger: invalid value ") + std::to_string(x) + " for '" + v.name + "' (" + v.description + ")");
  }
  for (size_t i = 0; i < n; ++i) integer_[vr[i]] = value[i];
  if (n > 0) dirty_ = true;  // every settable Integer is a parameter
  return fmi2OK;
}

fmi2Status Walker::set_boolean(const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
  require("fmi2SetBoolean", kSettable);
  check_arrays(vr, value, n, "fmi2SetBoolean");
  for (size_t i = 0; i < n; ++i) check_settable(variable(Type::kBoolean, vr[i], "fmi2SetBoolean"), "fmi2SetBoolean");
  for (size_t i = 0; i < n; ++i) boolean_[vr[i]] = value[i] != fmi2False;
  if (n > 0) dirty_ = true;  // every settable Boolean is a parameter
  return fmi2OK;
}

fmi2Status Walker::no_strings(bool get, const fmi2ValueReference vr[], size_t n) {
  require(get ? "fmi2GetString" : "fmi2SetString", get ? kGettable : kSettable);
  if (n > 0) {
    if (!vr) throw Error("fmi2Get/SetString: NULL array with nvr = " + std::to_string(n));
    throw Error("fmi2Get/SetString: unknown String value reference " + std::to_string(vr[0]) + " (BipedWalker has no String variables)");
  }
  return fmi2OK;
}

}  // namespace bipedpbc::fmu
