#include "bipedpbc/hardware.hpp"

#include <algorithm>
#include <cmath>

#include "bipedpbc/errors.hpp"
#include "bipedpbc/model.hpp"

namespace bipedpbc {

namespace {
void check(bool ok, const std::string& what) {
  if (!ok) throw Error(what);
}
bool non_negative(double x) { return std::isfinite(x) && x >= 0; }
}  // namespace

void ActuatorOptions::validate() const {
  check(non_negative(torque_limit), "torque_limit must be >= 0 N m (0: none), got " + std::to_string(torque_limit));
  check(non_negative(rate_limit), "rate_limit must be >= 0 N m/s (0: none), got " + std::to_string(rate_limit));
  check(non_negative(time_constant),
        "motor time_constant must be >= 0 s (0: none), got " + std::to_string(time_constant));
}

const char* to_string(VelocitySource v) noexcept {
  switch (v) {
    case VelocitySource::kExact: return "exact";
    case VelocitySource::kDifference: return "difference";
    case VelocitySource::kFiltered: return "filtered";
  }
  return "unknown";
}

VelocitySource velocity_source_from_string(const std::string& name) {
  for (VelocitySource v : {VelocitySource::kExact, VelocitySource::kDifference, VelocitySource::kFiltered})
    if (name == to_string(v)) return v;
  throw Error("velocity must be 'exact', 'difference' or 'filtered', got '" + name + "'");
}

void SensingOptions::validate() const {
  check(non_negative(encoder_resolution),
        "encoder_resolution must be >= 0 rad (0: exact), got " + std::to_string(encoder_resolution));
  check(non_negative(noise_std), "noise_std must be >= 0 rad (0: none), got " + std::to_string(noise_std));
  check(delay_samples >= 0 && delay_samples <= kMaxDelaySamples,
        "delay_samples must be 0 to " + std::to_string(kMaxDelaySamples) + ", got " + std::to_string(delay_samples));
  check(velocity == VelocitySource::kExact || velocity == VelocitySource::kDifference ||
            velocity == VelocitySource::kFiltered,
        "velocity must be exact, difference or filtered");
  check(std::isfinite(velocity_cutoff) && velocity_cutoff > 0,
        "velocity_cutoff must be a positive number (rad/s), got " + std::to_string(velocity_cutoff));
}

VecU relabel_joints(const VecU& v) noexcept {
  VecU r;
  r << v[1], v[0], v[3], v[2];
  return r;
}

// ---- the sensor -------------------------------------------------------------------------------

Sensor::Sensor(const SensingOptions& options, double period)
    : opt_((options.validate(), options)),
      period_(period),
      alpha_(options.velocity_cutoff * period / (1.0 + options.velocity_cutoff * period)),
      noise_(options.noise_seed) {
  check(std::isfinite(period) && period > 0, "the sensor needs a positive sampling period, got " + std::to_string(period));
}

VecQ Sensor::read(const VecQ& q) noexcept {
  VecQ r = q;
  if (opt_.noise_std > 0)
    for (int i = 0; i < kDof; ++i) r[i] += opt_.noise_std * noise_.normal();
  if (opt_.encoder_resolution > 0)
    for (int i = 0; i < kDof; ++i) r[i] = opt_.encoder_resolution * std::round(r[i] / opt_.encoder_resolution);
  return r;
}

const Sensor::Reading& Sensor::push(const VecQ& reading) noexcept {
  head_ = (head_ + 1) % (kMaxDelaySamples + 1);
  line_[head_] = Reading{reading, velocity_, impacts_};
  return line_[(head_ - opt_.delay_samples + (kMaxDelaySamples + 1)) % (kMaxDelaySamples + 1)];
}

const Sensor::Reading& Sensor::reset(const VecQ& q0, const VecQ& dq0) noexcept {
  noise_ = SplitMix64(opt_.noise_seed);
  last_reading_ = read(q0);
  velocity_ = dq0;
  impacts_ = 0;
  after_impact_ = false;
  for (Reading& r : line_) r = Reading{last_reading_, dq0, 0};
  head_ = 0;
  return line_[0];
}

const Sensor::Reading& Sensor::sample(const VecQ& q, const VecQ& dq) noexcept {
  const VecQ reading = read(q);
  if (opt_.velocity == VelocitySource::kExact) {
    velocity_ = dq;
  } else if (after_impact_) {
    after_impact_ = false;  // keep the predicted velocity: the last reading is from before the jump
  } else {
    const VecQ difference = (reading - last_reading_) / period_;
    velocity_ = opt_.velocity == VelocitySource::kDifference ? difference
                                                             : VecQ(velocity_ + alpha_ * (difference - velocity_));
  }
  last_reading_ = reading;
  return push(reading);
}

const Sensor::Reading& Sensor::impact(const VecQ& q, const VecQ& dq_predicted) noexcept {
  ++impacts_;
  last_reading_ = Model::relabel(last_reading_);
  velocity_ = dq_predicted;
  after_impact_ = true;
  fresh_ = Reading{read(q), velocity_, impacts_};
  return fresh_;
}

// ---- the actuators ----------------------------------------------------------------------------

Actuator::Actuator(const ActuatorOptions& options) : opt_((options.validate(), options)) {}

void Actuator::reset(double t, const VecU& u_command) noexcept {
  t_ = t;
  target_ = opt_.torque_limit > 0 ? u_command.cwiseMax(-opt_.torque_limit).cwiseMin(opt_.torque_limit) : u_command;
  start_ = target_;
}

void Actuator::command(double t, const VecU& u_command) noexcept {
  const VecU now = torque(t);
  VecU u = u_command;
  if (opt_.rate_limit > 0) {
    const double step = opt_.rate_limit * (t - t_);
    u = u.cwiseMax((target_.array() - step).matrix()).cwiseMin((target_.array() + step).matrix());
  }
  if (opt_.torque_limit > 0) u = u.cwiseMax(-opt_.torque_limit).cwiseMin(opt_.torque_limit);
  start_ = now;
  target_ = u;
  t_ = t;
}

VecU Actuator::torque(double t) const noexcept {
  if (!(opt_.time_constant > 0)) return target_;
  return target_ + (start_ - target_) * std::exp(-(t - t_) / opt_.time_constant);
}

void Actuator::impact() noexcept {
  start_ = relabel_joints(start_);
  target_ = relabel_joints(target_);
}

}  // namespace bipedpbc
