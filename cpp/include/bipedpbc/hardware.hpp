#pragma once
// What stands between a control law and a real robot (docs/hardware.md): motors that saturate,
// slew and lag, and sensors that quantize, add noise, arrive late and do not measure velocity.
// Every switch is off by default; with all of them off the simulator is the ideal one, bit for
// bit. Sensor and Actuator are fixed-size: after construction they allocate nothing and never
// throw, so they can sit in a control loop (and the MuJoCo plant of the Python package uses them
// through the bindings).
#include <string>

#include "bipedpbc/random.hpp"
#include "bipedpbc/types.hpp"

namespace bipedpbc {

struct ActuatorOptions {
  double torque_limit = 0.0;   ///< N m on every joint, |u_i| <= limit (RABBIT's motors: 150); 0 = none
  double rate_limit = 0.0;     ///< N m/s on every joint: the command moves at most this fast; 0 = none
  double time_constant = 0.0;  ///< s, first-order motor lag tau du/dt = u_target - u; 0 = none
  constexpr bool any() const noexcept { return torque_limit > 0 || rate_limit > 0 || time_constant > 0; }
  void validate() const;       ///< throws Error naming the bad option
};

/// The joint velocity the controller is given.
enum class VelocitySource {
  kExact,       ///< "exact": the true dq (an ideal sensor)
  kDifference,  ///< "difference": backward difference of the readings over one control period
  kFiltered,    ///< "filtered": that difference through a first-order low-pass at velocity_cutoff
};
const char* to_string(VelocitySource v) noexcept;
/// "exact", "difference" or "filtered"; throws Error naming the choices.
VelocitySource velocity_source_from_string(const std::string& name);

inline constexpr int kMaxDelaySamples = 16;

struct SensingOptions {
  double encoder_resolution = 0.0;  ///< rad per count on every angle (q1..q5); readings are whole counts; 0 = exact
  double noise_std = 0.0;           ///< rad, Gaussian noise added to every angle before quantization; 0 = none
  unsigned long long noise_seed = 0;
  int delay_samples = 0;            ///< the controller sees the readings of this many control instants ago (0..16)
  VelocitySource velocity = VelocitySource::kExact;
  /// rad/s, corner of the filtered difference: 2 pi 100 Hz, a tenth of the 1 kHz sampling rate;
  /// its phase lag at the 200/s closed-loop bandwidth is 18 degrees (docs/hardware.md measures
  /// the trade-off against the noise it passes).
  double velocity_cutoff = 628.3185307179586;
  constexpr bool any() const noexcept {
    return encoder_resolution > 0 || noise_std > 0 || delay_samples > 0 || velocity != VelocitySource::kExact;
  }
  void validate() const;            ///< throws Error naming the bad option
};

/// The controller's view of the robot, sampled at the control instants. A reading of an angle is
/// round((angle + noise) / resolution) * resolution; the velocity is the true one or estimated
/// from the readings; and both reach the controller delay_samples instants late.
///
/// Impacts. The estimator runs on the robot at the sensors' time: at an impact it relabels its
/// history (the same encoders, now on the other leg) and takes as its velocity the caller's
/// prediction of the post-impact velocity (the controller's own impact map of its estimate),
/// instead of differencing across the jump. What reaches the controller carries the labelling it
/// was read in (`impacts`), so a delayed controller acts in the old labelling until the impact
/// reaches it, as on hardware.
class Sensor {
 public:
  struct Reading {
    VecQ q, dq;        ///< what the controller sees
    long impacts = 0;  ///< impacts before it was read: its labelling
  };
  Sensor(const SensingOptions& options, double period);
  const SensingOptions& options() const noexcept { return opt_; }
  /// Starts at (q0, dq0): the first reading fills the delay line, the velocity estimate starts at
  /// the true dq0 (the case studies start mid-step with a known velocity).
  const Reading& reset(const VecQ& q0, const VecQ& dq0) noexcept;
  /// A control instant of the grid (one period after the last): what reaches the controller.
  const Reading& sample(const VecQ& q, const VecQ& dq) noexcept;
  /// At an impact, with the true post-impact state (q, dq, relabelled) and the predicted
  /// post-impact velocity estimate. With no delay, returns what the controller sees right away (a
  /// fresh reading); with a delay the controller sees nothing new until its next instant.
  const Reading& impact(const VecQ& q, const VecQ& dq_predicted) noexcept;
  /// The estimator's last reading and velocity (before an impact: what to predict it from).
  const VecQ& last_reading() const noexcept { return last_reading_; }
  const VecQ& velocity() const noexcept { return velocity_; }
  long impacts() const noexcept { return impacts_; }

 private:
  VecQ read(const VecQ& q) noexcept;  // noise, then quantization
  const Reading& push(const VecQ& reading) noexcept;

  SensingOptions opt_;
  double period_;
  double alpha_;  // the filter's gain per period, w T / (1 + w T) (backward Euler)
  SplitMix64 noise_;
  VecQ last_reading_ = VecQ::Zero(), velocity_ = VecQ::Zero();
  long impacts_ = 0;
  bool after_impact_ = false;  // no difference across the impact at the next instant
  Reading line_[kMaxDelaySamples + 1];  // ring buffer, newest at head_
  Reading fresh_;
  int head_ = 0;
};

/// The motors between the command and the joints: the command is rate-limited (from the last
/// target) and saturated into the target; the joint torque follows the target at once, or with
/// a first-order lag. An impact swaps which joint each motor drives in the controller's
/// labelling, so the state is relabelled with the legs.
class Actuator {
 public:
  explicit Actuator(const ActuatorOptions& options);
  const ActuatorOptions& options() const noexcept { return opt_; }
  /// Starts at time t with the motors already delivering `u_command` (saturated): no transient at t.
  void reset(double t, const VecU& u_command) noexcept;
  /// A control instant at time t >= the last one: the new command.
  void command(double t, const VecU& u_command) noexcept;
  /// Whether some joint's target is at the torque limit.
  bool saturated() const noexcept {
    return opt_.torque_limit > 0 && target_.cwiseAbs().maxCoeff() >= opt_.torque_limit;
  }
  /// The torque on the joints at time t >= the last command's.
  VecU torque(double t) const noexcept;
  const VecU& target() const noexcept { return target_; }
  void impact() noexcept;

 private:
  ActuatorOptions opt_;
  double t_ = 0.0;
  VecU start_ = VecU::Zero(), target_ = VecU::Zero();  // the lag runs from start_ at t_ toward target_
};

/// Swaps the legs in a vector of actuated-joint values (u or y): (1 2 3 4) -> (2 1 4 3).
VecU relabel_joints(const VecU& v) noexcept;

}  // namespace bipedpbc
