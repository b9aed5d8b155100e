#pragma once
// The variables of BipedWalker.fmu, in one table: the FMU takes its start values and access
// rules from it and the generator (describe.cpp) writes modelDescription.xml from it, so the two
// cannot disagree. Value references are counted per base type (Real; Integer and Enumeration;
// Boolean), as FMI 2.0 allows.
#include <cstddef>
#include <string>

#include "bipedpbc/setup.hpp"
#include "bipedpbc/simulator.hpp"

namespace bipedpbc::fmu {

enum class Type { kReal, kInteger, kEnumeration, kBoolean };
enum class Causality { kParameter, kInput, kOutput };

// Value references. Real:
enum RealRef : unsigned {
  kR1, kR2, kOmega, kKp, kKd, kUncertainty, kControlPeriod,
  kQOffset,                             // 4
  kVelocityScale = kQOffset + 4,
  kTau,                                 // 4 inputs
  kQ = kTau + 4,                        // 5
  kDq = kQ + 5,                         // 5
  kU = kDq + 5,                         // 4
  kTheta = kU + 4, kLyapunov, kLastPeriod, kLastLength, kHipX, kHipZ,
  // real-robot conditions (parameters) and what the run asked of the robot (outputs)
  kTorqueLimit, kRateLimit, kMotorTimeConstant, kMu, kEncoderResolution, kNoiseStd, kVelocityCutoff,
  kPeakTorque, kPeakFriction, kSaturatedFraction,
  kRealCount
};
// Integer and Enumeration:
enum IntegerRef : unsigned {
  kController, kSeed, kDistribution, kMaxSteps, kStepCount, kOutcome, kNoiseSeed, kDelaySamples, kVelocity,
  kIntegerCount
};
// Boolean:
enum BooleanRef : unsigned { kUnilateralContact, kFallen, kBooleanCount };

// Enumeration items. Controller k is entry k - 1 of bipedpbc::controller_registry(), named by
// fmi_name(); Distribution and Outcome are bipedpbc's own enum values.
enum ControllerKind { kFirstController = 1 };
enum DistributionKind { kSigns = static_cast<int>(Uncertainty::kSigns), kUniform = static_cast<int>(Uncertainty::kUniform) };

// Start values: the library's defaults. A gain parameter is named <law>.<gain> (value times I) or
// <law>.omega (the law's tuning rate), with <law> the registry name; walker.cpp reads them so.
inline constexpr SimulationOptions kDefaults{};
inline constexpr ActuatorOptions kActuatorDefaults = kDefaults.actuators;
inline constexpr SensingOptions kSensingDefaults = kDefaults.sensing;
inline constexpr double kRate = kDefaultRate;

/// A registry name as an FMI identifier: "ida-pbc" -> "ida_pbc".
inline std::string fmi_name(std::string name) {
  for (char& c : name) c = c == '-' ? '_' : c;
  return name;
}

struct Variable {
  const char* name;
  Type type;
  Causality causality;
  unsigned ref;
  double start;             // parameters and inputs (Booleans 0/1)
  const char* unit;         // "" for none
  const char* declared;     // Enumeration type name, "" otherwise
  const char* description;
};

// clang-format off
inline constexpr Variable kVariables[] = {
  {"controller", Type::kEnumeration, Causality::kParameter, kController, kFirstController, "", "Controller", "walking controller"},
  {"ida_pbc.R1", Type::kReal, Causality::kParameter, kR1, kRate, "", "", "IDA-PBC gain R1 = value * I (4)"},
  {"ida_pbc.R2", Type::kReal, Causality::kParameter, kR2, kRate, "", "", "IDA-PBC gain R2 = value * I (4)"},
  {"pbc.omega", Type::kReal, Causality::kParameter, kOmega, kRate, "rad/s", "",
   "[6] gains Kp = omega^2 Mbar*, Kd = 2 omega Mbar*, Mbar* the reduced inertia at mid-step (nominal robot)"},
  {"io_lin.Kp", Type::kReal, Causality::kParameter, kKp, kRate * kRate, "", "", "IO-linearization gain Kp = value * I (4), 1/s^2"},
  {"io_lin.Kd", Type::kReal, Causality::kParameter, kKd, 2 * kRate, "", "", "IO-linearization gain Kd = value * I (4), 1/s"},
  {"uncertainty.fraction", Type::kReal, Causality::kParameter, kUncertainty, 0, "", "",
   "controller-model error: masses, inertias and CoM distances scaled by (1 + fraction s_i), fraction in [0, 1)"},
  {"uncertainty.seed", Type::kInteger, Causality::kParameter, kSeed, 0, "", "", "seed of the s_i draws (>= 0)"},
  {"uncertainty.distribution", Type::kEnumeration, Causality::kParameter, kDistribution, kSigns, "", "Distribution",
   "how the s_i are drawn"},
  {"control_period", Type::kReal, Causality::kParameter, kControlPeriod, kDefaults.control_period, "s", "",
   "controller sampling period (zero-order hold); 0 = continuous control"},
  {"q_offset[1]", Type::kReal, Causality::kParameter, kQOffset + 0, kCaseStudyQOffset[0], "rad", "", "initial offset of q1 from the gait at theta+"},
  {"q_offset[2]", Type::kReal, Causality::kParameter, kQOffset + 1, kCaseStudyQOffset[1], "rad", "", "initial offset of q2 from the gait at theta+"},
  {"q_offset[3]", Type::kReal, Causality::kParameter, kQOffset + 2, kCaseStudyQOffset[2], "rad", "", "initial offset of q3 from the gait at theta+"},
  {"q_offset[4]", Type::kReal, Causality::kParameter, kQOffset + 3, kCaseStudyQOffset[3], "rad", "", "initial offset of q4 from the gait at theta+"},
  {"velocity_scale", Type::kReal, Causality::kParameter, kVelocityScale, kCaseStudyVelocityScale, "", "",
   "initial velocity = velocity_scale * the orbit's velocity at theta+"},
  {"max_steps", Type::kInteger, Causality::kParameter, kMaxSteps, 1000, "", "",
   "the simulation terminates after this many steps (1 to 100000)"},
  {"unilateral_contact", Type::kBoolean, Causality::kParameter, kUnilateralContact, kDefaults.unilateral_contact, "", "",
   "a stance foot that would need to pull on the ground is a fall"},
  {"torque_limit", Type::kReal, Causality::kParameter, kTorqueLimit, kActuatorDefaults.torque_limit, "N.m", "",
   "per-joint torque saturation (RABBIT: 150); 0 = none"},
  {"rate_limit", Type::kReal, Causality::kParameter, kRateLimit, kActuatorDefaults.rate_limit, "", "",
   "per-joint torque rate limit, N.m/s; 0 = none"},
  {"motor_time_constant", Type::kReal, Causality::kParameter, kMotorTimeConstant, kActuatorDefaults.time_constant, "s",
   "", "first-order motor lag; 0 = none"},
  {"mu", Type::kReal, Causality::kParameter, kMu, 0, "", "",
   "friction coefficient of the enforced friction cone (RABBIT: 0.6); 0 = not enforced"},
  {"encoder_resolution", Type::kReal, Causality::kParameter, kEncoderResolution, kSensingDefaults.encoder_resolution,
   "rad", "", "encoder quantization of every angle (14 bits: 2 pi / 16384); 0 = exact"},
  {"noise_std", Type::kReal, Causality::kParameter, kNoiseStd, kSensingDefaults.noise_std, "rad", "",
   "Gaussian noise on the angle readings; 0 = none"},
  {"noise_seed", Type::kInteger, Causality::kParameter, kNoiseSeed, 0, "", "", "seed of the sensor noise (>= 0)"},
  {"delay_samples", Type::kInteger, Causality::kParameter, kDelaySamples, kSensingDefaults.delay_samples, "", "",
   "the controller sees the readings of this many control instants ago (0 to 16)"},
  {"velocity", Type::kEnumeration, Causality::kParameter, kVelocity, static_cast<int>(kSensingDefaults.velocity), "",
   "Velocity", "the velocity the controller sees"},
  {"velocity_cutoff", Type::kReal, Causality::kParameter, kVelocityCutoff, kSensingDefaults.velocity_cutoff, "rad/s", "",
   "corner of the filtered velocity"},
  {"tau_disturbance[1]", Type::kReal, Causality::kInput, kTau + 0, 0, "N.m", "", "disturbance torque added on joint 1 (stance hip)"},
  {"tau_disturbance[2]", Type::kReal, Causality::kInput, kTau + 1, 0, "N.m", "", "disturbance torque added on joint 2 (swing hip)"},
  {"tau_disturbance[3]", Type::kReal, Causality::kInput, kTau + 2, 0, "N.m", "", "disturbance torque added on joint 3 (stance knee)"},
  {"tau_disturbance[4]", Type::kReal, Causality::kInput, kTau + 3, 0, "N.m", "", "disturbance torque added on joint 4 (swing knee)"},
  {"q[1]", Type::kReal, Causality::kOutput, kQ + 0, 0, "rad", "", "stance hip angle q1"},
  {"q[2]", Type::kReal, Causality::kOutput, kQ + 1, 0, "rad", "", "swing hip angle q2"},
  {"q[3]", Type::kReal, Causality::kOutput, kQ + 2, 0, "rad", "", "stance knee angle q3"},
  {"q[4]", Type::kReal, Causality::kOutput, kQ + 3, 0, "rad", "", "swing knee angle q4"},
  {"q[5]", Type::kReal, Causality::kOutput, kQ + 4, 0, "rad", "", "torso angle q5 from the vertical"},
  {"dq[1]", Type::kReal, Causality::kOutput, kDq + 0, 0, "rad/s", "", "dq1/dt"},
  {"dq[2]", Type::kReal, Causality::kOutput, kDq + 1, 0, "rad/s", "", "dq2/dt"},
  {"dq[3]", Type::kReal, Causality::kOutput, kDq + 2, 0, "rad/s", "", "dq3/dt"},
  {"dq[4]", Type::kReal, Causality::kOutput, kDq + 3, 0, "rad/s", "", "dq4/dt"},
  {"dq[5]", Type::kReal, Causality::kOutput, kDq + 4, 0, "rad/s", "", "dq5/dt"},
  {"u[1]", Type::kReal, Causality::kOutput, kU + 0, 0, "N.m", "", "controller torque on joint 1 (held; without the disturbance)"},
  {"u[2]", Type::kReal, Causality::kOutput, kU + 1, 0, "N.m", "", "controller torque on joint 2"},
  {"u[3]", Type::kReal, Causality::kOutput, kU + 2, 0, "N.m", "", "controller torque on joint 3"},
  {"u[4]", Type::kReal, Causality::kOutput, kU + 3, 0, "N.m", "", "controller torque on joint 4"},
  {"theta", Type::kReal, Causality::kOutput, kTheta, 0, "rad", "", "gait phase variable theta(q)"},
  {"lyapunov", Type::kReal, Causality::kOutput, kLyapunov, 0, "", "",
   "controller Lyapunov value at the current state: H_d (ida_pbc), V (pbc), |y|^2 (io_lin)"},
  {"step_count", Type::kInteger, Causality::kOutput, kStepCount, 0, "", "", "steps completed (impacts)"},
  {"last_step_period", Type::kReal, Causality::kOutput, kLastPeriod, 0, "s", "", "period of the last completed step (0 before)"},
  {"last_step_length", Type::kReal, Causality::kOutput, kLastLength, 0, "m", "", "length of the last completed step (0 before)"},
  {"hip_x", Type::kReal, Causality::kOutput, kHipX, 0, "m", "", "hip position, world x (the first stance foot at 0)"},
  {"hip_z", Type::kReal, Causality::kOutput, kHipZ, 0, "m", "", "hip height above the ground"},
  {"fallen", Type::kBoolean, Causality::kOutput, kFallen, 0, "", "",
   "the walker stopped: it fell or an impact was invalid (outcome says which)"},
  {"outcome", Type::kEnumeration, Causality::kOutput, kOutcome, 0, "", "Outcome", "state of the simulation"},
  {"peak_torque", Type::kReal, Causality::kOutput, kPeakTorque, 0, "N.m", "", "max |u_i| applied so far"},
  {"peak_friction_ratio", Type::kReal, Causality::kOutput, kPeakFriction, 0, "", "",
   "max |F_t|/F_n of the stance foot at the control instants so far"},
  {"saturated_fraction", Type::kReal, Causality::kOutput, kSaturatedFraction, 0, "", "",
   "share of the control instants with some joint at the torque limit"},
};
// clang-format on
inline constexpr std::size_t kVariableCount = sizeof(kVariables) / sizeof(kVariables[0]);

struct EnumItem {
  const char* type;
  const char* name;
  int value;
  const char* description;
};
inline constexpr EnumItem kEnumItems[] = {
  // Controller: the registry's laws, written by describe.cpp.
  {"Velocity", "exact", static_cast<int>(VelocitySource::kExact), "the true joint velocity"},
  {"Velocity", "difference", static_cast<int>(VelocitySource::kDifference), "backward difference of the readings"},
  {"Velocity", "filtered", static_cast<int>(VelocitySource::kFiltered), "that difference, low-pass filtered"},
  {"Distribution", "signs", kSigns, "s_i = +1 or -1"},
  {"Distribution", "uniform", kUniform, "s_i uniform in [-1, 1]"},
  // Same values as bipedpbc::Outcome.
  {"Outcome", "running", 0, "walking"},
  {"Outcome", "completed", 1, "max_steps steps done"},
  {"Outcome", "fell", 2, "fell (the log says which rule)"},
  {"Outcome", "invalid_impact", 3, "an impact was physically impossible"},
  {"Outcome", "solver_failure", 4, "the integrator or the controller failed"},
};

}  // namespace bipedpbc::fmu
