#include "bipedpbc/simulator.hpp"
#include "bipedpbc/math.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <limits>

namespace bipedpbc {

const char* to_string(Outcome o) noexcept {
  switch (o) {
    case Outcome::kRunning: return "running";
    case Outcome::kCompleted: return "completed";
    case Outcome::kFell: return "fell";
    case Outcome::kInvalidImpact: return "invalid_impact";
    case Outcome::kSolverFailure: return "solver_failure";
  }
  return "unknown";
}

void SimulationOptions::validate() const {
  auto bad = [](const char* what) { throw Error(std::string("simulation option ") + what); };
  if (!std::isfinite(control_period) || control_period < 0) bad("control_period must be >= 0 (0: continuous)");
  if (!std::isfinite(output_period) || output_period <= 0) bad("output_period must be positive");
  if (record_every < 1) bad("record_every must be at least 1");
  if (steps < 1 || steps > kMaxSteps) bad(("steps must be 1 to " + std::to_string(kMaxSteps)).c_str());
  if (!(rtol > 0) || !(atol > 0)) bad("rtol and atol must be positive");
  if (!(max_step_factor > 1)) bad("max_step_factor must be greater than 1");
  if (!(backward_margin > 0)) bad("backward_margin must be positive");
  if (!(friction > 0)) bad("friction must be positive");
  actuators.validate();
  sensing.validate();
  if ((actuators.any() || sensing.any()) && !(control_period > 0))
    bad("real-robot conditions (actuators, sensing) need a sampled controller: control_period > 0");
}

namespace {
// The hold makes a CVODE step per interval anyway: beyond order 5 Adams only adds work (measured
// in bench/RESULTS.md).
constexpr int kMaxOrder = 5;
// swing foot, hip, stance knee, swing knee, torso top, theta backward, stance normal force,
// friction cone (mu F_n - |F_t|)
constexpr int kRoots = 8;

Vec2 sin_cos(double angle) noexcept {
  Vec2 r;
  math::sincos(angle, r.x(), r.y());
  return r;
}
// The terms of the stance force the root function evaluates and keeps for the next sample:
// those torque_step_at reads.
constexpr unsigned kRootTerms = ModelTerms::kTorqueStep;
const char* const kFallRoot[kRoots] = {"", "hip below the ground", "stance knee below the ground",
                                       "swing knee below the ground", "torso below the ground",
                                       "walking backward (theta fell below theta+ - margin)",
                                       "stance foot would need to pull on the ground",
                                       "stance foot would slip (|F_t|/F_n reached mu)"};
}  // namespace

// The zero-order hold and CVODE. At a control instant t_k the torque jumps, so the derivatives
// x', x'' and x''' of the state jump by D1, D2 and D3 (Model::torque_step). Restarting CVODE
// there throws its history away: Adams starts again at order 1 with tiny steps, about six steps
// per 1 ms interval. Instead CVODE integrates y = x - offset(t), where each instant adds
// (t - t_k) D1 + (t - t_k)^2 / 2 D2 + (t - t_k)^3 / 6 D3 to the offset: y is then smooth to third
// order across t_k, and CVODE goes on at its order with its step size, about one step per
// interval. The physics is unchanged (x = y + offset exactly, u held), only what the integrator
// sees is smoother. Error weights and root functions are those of x; the offset is dropped at
// every restart (start, impact, disturbance) and before its size would cost digits of x.
// docs/simulation.md has the measurements.
struct SimulatorCallbacks {
  static int rhs(double t, const double* y, double* dx, void* user) noexcept {
    auto* s = static_cast<Simulator*>(user);
    const VecX x = Eigen::Map<const VecX>(y) + s->offset_.value(t);
    const Eigen::Map<const VecQ> q(x.data()), dq(x.data() + kDof);
    ControlOutput c;
    if (s->opt_.control_period == 0.0 && s->controller_.compute(q, dq, c) != Status::kOk) return -1;
    VecX f;
    if (!s->plant_rate(x, s->opt_.control_period == 0.0 ? c.u : s->torque_at(t), f)) return -1;
    Eigen::Map<VecX> out(dx);
    out = f - s->offset_.rate(t);
    return 0;
  }
  static int roots(double t, const double* y, double* g, void* user) noexcept {
    auto* s = static_cast<Simulator*>(user);
    const VecX x = Eigen::Map<const VecX>(y) + s->offset_.value(t);
    const Eigen::Map<const VecQ> q(x.data());
    const LinkTrig tr = s->plant_.trig(q);
    const Points p = s->plant_.points_at(tr);
    g[0] = p.swing_foot.y();
    g[1] = p.hip.y();
    g[2] = p.stance_knee.y();
    g[3] = p.swing_knee.y();
    g[4] = p.torso_top.y();
    // r sin(theta - theta_min), r the hip's distance from the stance foot, without an atan2: the
    // sign of theta - theta_min while the hip is above the ground (|theta| < pi/2) and
    // |theta_min| < pi/2. A margin that puts theta_min lower is never reached before the hip
    // touches the ground: no root.
    g[5] = s->backward_check_ ? p.hip.x() * s->backward_.y() - p.hip.y() * s->backward_.x() : 1.0;
    g[6] = g[7] = 1.0;  // positive: no event
    if (s->opt_.unilateral_contact || s->opt_.enforce_friction) {
      // The stance foot's force between control instants (its jumps at the instants, when the
      // torque changes, are checked by contact_admissible).
      const Eigen::Map<const VecQ> dq(x.data() + kDof);
      ControlOutput c;
      if (s->opt_.control_period == 0.0 && s->controller_.compute(q, dq, c) != Status::kOk) return -1;
      const VecU u = s->opt_.control_period == 0.0 ? c.u : s->torque_at(t);
      // The terms are kept with their state: CVODE stops at each sample, where the sample reads
      // them instead of evaluating them again (sample_control).
      s->sample_terms_ = nullptr;  // the time moved on (and they may be these)
      ModelTerms& m = s->root_terms_;
      m.trig = tr;
      s->plant_.complete_terms(m, dq, 0, kRootTerms);
      s->root_state_ = x;
      s->root_terms_set_ = m.mass_factored;
      if (!m.mass_factored) return -1;
      const VecQ ddq = Model::acceleration_at(m, u + s->disturbance_);
      if (!ddq.allFinite()) return -1;
      const Vec2 force = s->plant_.stance_force_at(tr, dq, ddq);
      if (s->opt_.unilateral_contact) g[6] = force.y();
      if (s->opt_.enforce_friction) g[7] = s->opt_.friction * force.y() - std::abs(force.x());
    }
    return 0;
  }
  static int weights(double t, const double* y, double* w, void* user) noexcept {
    auto* s = static_cast<Simulator*>(user);
    const VecX x = Eigen::Map<const VecX>(y) + s->offset_.value(t);
    if (!x.allFinite()) return -1;
    Eigen::Map<VecX> out(w);
    out = (s->opt_.rtol * x.cwiseAbs().array() + s->opt_.atol).inverse().matrix();
    return 0;
  }
};

Simulator::Simulator(const Model& plant, const Controller& controller, const SimulationOptions& options)
    : plant_(plant),
      controller_(controller),
      opt_((options.validate(), options)),
      solver_(kStateSize, &SimulatorCallbacks::rhs, this,
              OdeOptions{OdeOptions::Method::kAdams, options.rtol, options.atol, 200000, 0.0, kMaxOrder}, kRoots,
              &SimulatorCallbacks::roots),
      nominal_period_(controller.gait().period > 0 ? controller.gait().period : 1.0),
      backward_(sin_cos(controller.gait().theta_plus - options.backward_margin)),
      backward_check_(std::abs(controller.gait().theta_plus - options.backward_margin) < M_PI / 2),
      sensor_(options.sensing, options.control_period > 0 ? options.control_period : 1.0),
      actuator_(options.actuators),
      sensing_(options.sensing.any()),
      actuating_(options.actuators.any()),
      lag_(options.actuators.time_constant > 0) {
  share_terms_ = controller.terms_needed() != 0 && !sensing_ && controller.model().parameters() == plant.parameters();
  shared_needs_ = controller.terms_needed() | ModelTerms::kTorqueStep;
  try {
    controller.gait().check_against(plant);
  } catch (const Error& e) {
    throw Error(std::string("simulation: the gait does not fit the plant: ") + e.what());
  }
  detail::check_record_size(opt_, nominal_period_, detail::kRecordBytesPerSample<kDof>);
  const int falling[kRoots] = {-1, -1, -1, -1, -1, -1, -1, -1};
  if (solver_.set_root_direction(falling) != Status::kOk ||
      solver_.set_error_weights(&SimulatorCallbacks::weights) != Status::kOk)
    throw Error(std::string("simulation: CVODE set-up failed: ") + solver_.last_message());
  steps_.reserve(options.steps);
}

void Simulator::reset(const VecQ& q0, const VecQ& dq0) {
  if (!q0.allFinite() || !dq0.allFinite()) throw Error("simulation: initial state contains NaN or Inf");
  const Points p = plant_.points(q0);
  if (p.swing_foot.y() < -1e-9)
    throw Error("simulation: the swing foot starts below the ground (z = " + std::to_string(p.swing_foot.y()) + " m)");
  if (p.hip.y() <= 0) throw Error("simulation: the hip starts below the ground");
  t_ = t_step_start_ = 0.0;
  sample_index_ = 0;
  t_next_sample_ = opt_.control_period;
  t_next_output_ = opt_.output_period;
  q_ = q0;
  dq_ = dq0;
  foot_x_ = 0.0;
  outcome_ = Outcome::kRunning;
  reason_.clear();
  solver_flag_ = 0;
  steps_.clear();
  stats_ = RunStats{};
  samples_on_root_terms_ = 0;
  traj_ = Trajectory{};
  if (opt_.record) {
    const size_t n = detail::record_capacity(opt_, nominal_period_);
    traj_.t.reserve(n); traj_.q.reserve(n); traj_.dq.reserve(n); traj_.u.reserve(n);
    traj_.step.reserve(n); traj_.lyapunov.reserve(n); traj_.hip_x.reserve(n);
  }
  need_reset_ = true;
  started_ = true;
  if (sample_control(Instant::kStart)) record();
}


void Simulator::end(Outcome o, std::string reason) noexcept {
  outcome_ = o;
  reason_ = std::move(reason);
}

// A control instant: the controller sees the state through the sensors, and its command reaches
// the joints through the motors. With both ideal it sees (q, dq) and u is its command.
bool Simulator::sample_control(Instant when) noexcept {
  sample_terms_ = nullptr;
  const Sensor::Reading* seen = nullptr;
  if (sensing_) {
    if (when == Instant::kStart) {
      seen = &sensor_.reset(q_, dq_);
    } else if (when == Instant::kGrid) {
      seen = &sensor_.sample(q_, dq_);
    } else {
      // The estimator's velocity after the jump: the controller's own impact map of its estimate
      // (the true one for exact velocities); kept if that map fails.
      VecQ predicted = dq_;
      ImpactResult imp;
      if (opt_.sensing.velocity != VelocitySource::kExact &&
          controller_.model().impact(sensor_.last_reading(), sensor_.velocity(), imp) ==
              Status::kOk)
        predicted = imp.dq_plus;
      else if (opt_.sensing.velocity != VelocitySource::kExact)
        predicted = Model::relabel(sensor_.velocity());
      seen = &sensor_.impact(q_, predicted);
      if (opt_.sensing.delay_samples > 0) {
        // The controller learns of the impact only when its reading arrives: until then the motors
        // keep their torques, now on the joints of the other labelling.
        u_applied_ = actuating_ ? actuator_.torque(t_) : relabel_joints(u_applied_);
        return true;
      }
    }
  }
  Status s;
  if (seen) {
    s = controller_.compute(seen->q, seen->dq, control_);
  } else if (share_terms_ && q_.allFinite() && dq_.allFinite()) {
    if (root_terms_here()) {
      plant_.complete_terms(root_terms_, dq_, kRootTerms, shared_needs_);
      root_terms_set_ = false;  // they are the sample's now
      sample_terms_ = &root_terms_;
      ++samples_on_root_terms_;
    } else {
      own_terms_.trig = plant_.trig(q_);  // filled in place: plant_.terms would return a copy
      plant_.complete_terms(own_terms_, dq_, 0, shared_needs_);
      sample_terms_ = &own_terms_;
    }
    s = controller_.compute_at(*sample_terms_, q_, dq_, control_);
  } else {
    s = controller_.compute(q_, dq_, control_);
  }
  if (s != Status::kOk) {
    end(Outcome::kSolverFailure, std::string("controller failed: ") + to_string(s));
    return false;
  }
  // A reading from before an impact the controller has not seen: its torques are for the old
  // labelling, and the motors drive the joints of the new one.
  const VecU command = seen && (sensor_.impacts() - seen->impacts) % 2 ? relabel_joints(control_.u) : control_.u;
  if (actuating_) {
    if (when == Instant::kStart) actuator_.reset(t_, command);
    else actuator_.command(t_, command);
    u_applied_ = actuator_.torque(t_);
    stats_.saturated_samples += actuator_.saturated();
  } else {
    u_applied_ = command;
  }
  ++stats_.samples;
  stats_.peak_torque = std::max(stats_.peak_torque, u_applied_.cwiseAbs().maxCoeff());
  return true;
}

void Simulator::record(double lyapunov) noexcept {
  if (!opt_.record) return;
  traj_.t.push_back(t_);
  traj_.q.push_back(q_);
  traj_.dq.push_back(dq_);
  traj_.u.push_back(torque_at(t_));
  traj_.step.push_back(static_cast<int>(steps_.size()));
  traj_.lyapunov.push_back(lyapunov);
  traj_.hip_x.push_back(foot_x_ + plant_.hip(q_).x());
}

bool Simulator::plant_rate(const VecX& x, const VecU& u, VecX& dx) noexcept {
  VecQ ddq;
  if (plant_.forward_dynamics(x.head<kDof>(), x.tail<kDof>(), u + disturbance_, ddq) != Status::kOk) return false;
  dx << x.tail<kDof>(), ddq;
  return true;
}

bool Simulator::check_contact() noexcept {
  VecQ ddq;
  Vec2 F;
  if (plant_.forward_dynamics(q_, dq_, torque_at(t_) + disturbance_, ddq, F) != Status::kOk) {
    end(Outcome::kSolverFailure, "plant mass matrix not positive definite");
    return false;
  }
  return contact_admissible(F);
}

namespace detail {

std::string contact_problem(const Vec2& F, const SimulationOptions& opt, double t) {
  char buf[160];
  if (opt.unilateral_contact && F.y() < 0)
    std::snprintf(buf, sizeof buf, "stance foot would need to pull on the ground (F_n = %.3g N at t = %.4f s)", F.y(), t);
  else
    std::snprintf(buf, sizeof buf, "stance foot would slip (|F_t|/F_n = %.3g > mu at t = %.4f s)", std::abs(F.x()) / F.y(), t);
  return buf;
}

std::size_t record_capacity(const SimulationOptions& opt, double period) noexcept {
  const double horizon = opt.steps * period * 1.5;
  return static_cast<std::size_t>(horizon / (opt.control_period > 0 ? opt.control_period : opt.output_period) /
                                  opt.record_every) +
         4 * static_cast<std::size_t>(opt.steps) + 16;
}

void check_record_size(const SimulationOptions& opt, double period, double bytes_per_sample) {
  if (!opt.record) return;
  const double bytes = static_cast<double>(record_capacity(opt, period)) * bytes_per_sample;
  if (bytes > kMaxRecordBytes)
    throw Error("simulation: recording " + std::to_string(opt.steps) + " steps would take about " +
                std::to_string(static_cast<long>(bytes / 1e9)) + " GB; ask for fewer steps or record = false");
}

std::string impact_problem(const Vec2& impulse, const Vec2& liftoff, const SimulationOptions& opt, int step) {
  char buf[200];
  if (impulse.y() <= 0) {
    std::snprintf(buf, sizeof buf, "negative normal impulse (%.3g N s) at the impact of step %d", impulse.y(), step);
    return buf;
  }
  if (liftoff.y() <= 0) {
    std::snprintf(buf, sizeof buf, "the old stance foot would not lift off (vz = %.3g m/s) at the impact of step %d",
                  liftoff.y(), step);
    return buf;
  }
  if (opt.enforce_friction && std::abs(impulse.x()) > opt.friction * impulse.y()) {
    std::snprintf(buf, sizeof buf, "impact impulse outside the friction cone (|I_t|/I_n = %.3g) at step %d",
                  std::abs(impulse.x()) / impulse.y(), step);
    return buf;
  }
  return {};
}

}  // namespace detail

bool Simulator::contact_admissible(const Vec2& F) noexcept {
  if (F.y() > 0) stats_.peak_friction_ratio = std::max(stats_.peak_friction_ratio, std::abs(F.x()) / F.y());
  if (!detail::contact_admissible(F, opt_)) {
    end(Outcome::kFell, detail::contact_problem(F, opt_, t_));
    return false;
  }
  if (t_ - t_step_start_ > opt_.max_step_factor * nominal_period_) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "step %d lasted longer than %.3g s (%.3g x the gait period)", steps_completed(),
                  opt_.max_step_factor * nominal_period_, opt_.max_step_factor);
    end(Outcome::kFell, buf);
    return false;
  }
  return true;
}

bool Simulator::root_terms_here() const noexcept {
  return root_terms_set_ && std::memcmp(root_state_.data(), q_.data(), sizeof q_) == 0 &&
         std::memcmp(root_state_.data() + kDof, dq_.data(), sizeof dq_) == 0;
}

bool Simulator::absorb_torque_jump(const VecU& u_before) noexcept {
  Model::TorqueStep j;
  const VecU before = u_before + disturbance_, after = u_applied_ + disturbance_;
  // The sample's terms, or else (a controller with its own terms) the root function's at this
  // state: they are what torque_step_at reads.
  const ModelTerms* terms = sample_terms_ ? sample_terms_ : root_terms_here() ? &root_terms_ : nullptr;
  const Status status = terms ? plant_.torque_step_at(*terms, dq_, before, after, j)
                              : plant_.torque_step(q_, dq_, before, after, j);
  sample_terms_ = nullptr;
  if (status != Status::kOk) {
    end(Outcome::kSolverFailure, std::string("plant dynamics at the torque step: ") + to_string(status));
    return false;
  }
  if (!contact_admissible(j.stance_force)) return false;
  // x = y + offset loses about eps (|c0| + s |c1| + s^2 |c2| + s^3 |c3|) of x to rounding:
  // restart before that reaches 1 % of atol.
  if (std::numeric_limits<double>::epsilon() * offset_.rounding_scale(t_) > 1e-2 * opt_.atol) {
    need_reset_ = true;
    return true;
  }
  // offset += (t - t_k) d1 + (t - t_k)^2 / 2 d2 + (t - t_k)^3 / 6 d3, in powers of t - t0
  const double s = t_ - offset_.t0;
  offset_.c0 += s * (0.5 * s * j.d2 - j.d1) - (s * s * s / 6) * j.d3;
  offset_.c1 += j.d1 - s * j.d2 + (0.5 * s * s) * j.d3;
  offset_.c2 += 0.5 * j.d2 - (0.5 * s) * j.d3;
  offset_.c3 += j.d3 / 6;
  return true;
}

void Simulator::handle_root(const int* which) noexcept {
  for (int i = 1; i < kRoots; ++i) {
    if (which[i] != 0) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s at t = %.4f s in step %d", kFallRoot[i], t_, steps_completed());
      record();
      end(Outcome::kFell, buf);
      return;
    }
  }
  if (which[0] == 0) return;
  if (plant_.swing_foot(q_).x() <= 0.0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "swing foot hit the ground behind the stance foot at t = %.4f s in step %d", t_,
                  steps_completed());
    record();
    end(Outcome::kFell, buf);
    return;
  }
  apply_impact();
}

void Simulator::apply_impact() noexcept {
  StepRecord rec;
  ControlOutput now;
  const bool ok_before = controller_.compute(q_, dq_, now) == Status::kOk;
  if (ok_before) rec.lyapunov_before = now.lyapunov;
  // Continuous control: the torque acting now. Under the hold the record keeps the held torque;
  // the Lyapunov value recorded is the one at the pre-impact state.
  if (ok_before && opt_.control_period == 0.0) {
    control_ = now;
    u_applied_ = now.u;
  }
  record(ok_before ? now.lyapunov : control_.lyapunov);  // pre-impact side (the held torque under a hold)
  rec.index = steps_completed();
  rec.t_start = t_step_start_;
  rec.t_impact = t_;
  rec.period = t_ - t_step_start_;
  rec.length = plant_.swing_foot(q_).x();
  rec.q_minus = q_;
  rec.dq_minus = dq_;
  ImpactResult imp;
  const Status s = plant_.impact(q_, dq_, imp);
  rec.impulse = imp.impulse;
  rec.liftoff_velocity = imp.liftoff_velocity;
  if (s != Status::kOk) {
    end(Outcome::kInvalidImpact, "impact map singular");
    return;
  }
  std::string why = detail::impact_problem(imp.impulse, imp.liftoff_velocity, opt_, rec.index);
  if (!why.empty()) {
    end(Outcome::kInvalidImpact, std::move(why));
    return;
  }
  foot_x_ += rec.length;
  q_ = imp.q_plus;
  dq_ = imp.dq_plus;
  rec.q_plus = q_;
  rec.dq_plus = dq_;
  t_step_start_ = t_;
  need_reset_ = true;  // the state jumped
  if (actuating_) actuator_.impact();  // the motors stay on their joints: relabel their state
  if (!sample_control(Instant::kImpact)) return;
  rec.lyapunov_after = control_.lyapunov;
  if (sensing_ && opt_.sensing.delay_samples > 0) {  // not sampled: the value at the true state
    ControlOutput after;
    if (controller_.compute(q_, dq_, after) == Status::kOk) rec.lyapunov_after = after.lyapunov;
  }
  steps_.push_back(rec);
  record();  // post-impact side
  if (steps_completed() >= opt_.steps) {
    end(Outcome::kCompleted, "completed " + std::to_string(opt_.steps) + " steps");
    return;
  }
}

Outcome Simulator::advance_to(double t_target) noexcept {
  if (!started_) {
    end(Outcome::kSolverFailure, "run() or advance_to() before reset(): give the start state with reset(q0, dq0) first");
    return outcome_;
  }
  const bool zoh = opt_.control_period > 0.0;
  double x[kStateSize];
  while (outcome_ == Outcome::kRunning && t_ < t_target) {
    // CVODE never steps past the next sample (or output instant); a target before it is an
    // interpolated state, so that stopping anywhere does not cut CVODE's steps short.
    const double t_grid = zoh ? t_next_sample_ : t_next_output_;
    const bool at_check = t_grid <= t_target;
    const double t_out = at_check ? t_grid : t_target;
    Eigen::Map<VecQ> xq(x), xdq(x + kDof);
    if (need_reset_) {
      // The torque or the state just jumped (start, impact, new disturbance): a jump of the
      // contact force is no crossing the root function could see, so check it here.
      if (!check_contact()) break;
      offset_ = HoldOffset{};
      offset_.t0 = t_;
      xq = q_;
      xdq = dq_;
      // A small first step instead of CVODE's estimate, which costs extra RHS evaluations at
      // every restart; the step-size controller grows it within the first steps.
      solver_.set_initial_step(1e-3 * (zoh ? opt_.control_period : opt_.output_period));
      if (solver_.reset(t_, x) != Status::kOk) {
        end(Outcome::kSolverFailure, "CVodeReInit failed");
        break;
      }
      need_reset_ = false;
    }
    OdeSolver::Result r;
    const Status s = solver_.advance(t_out, x, t_grid, r);
    t_ = r.t;
    const VecX state = Eigen::Map<const VecX>(x) + offset_.value(t_);
    q_ = state.head<kDof>();
    dq_ = state.tail<kDof>();
    if (s != Status::kOk) {
      solver_flag_ = r.flag;
      end(Outcome::kSolverFailure, std::string("CVODE failed (flag ") + std::to_string(r.flag) + "): " + solver_.last_message());
      break;
    }
    if (r.root) {
      handle_root(r.roots_found);
      continue;
    }
    if (!at_check || t_ < t_out) continue;  // reached a communication point only
    ++sample_index_;
    if (zoh) {
      t_next_sample_ = static_cast<double>(sample_index_ + 1) * opt_.control_period;
      const VecU u_before = u_applied_;
      if (!sample_control(Instant::kGrid)) break;
      record_sample();
      if (opt_.restart_at_samples || lag_) {
        if (!check_contact()) break;  // now, not at the next call
        need_reset_ = true;
      } else if (!absorb_torque_jump(u_before)) {
        break;
      }
    } else {
      t_next_output_ = static_cast<double>(sample_index_ + 1) * opt_.output_period;
      ControlOutput c;
      if (controller_.compute(q_, dq_, c) == Status::kOk) {
        control_ = c;
        u_applied_ = c.u;
      }
      record_sample();
    }
  }
  return outcome_;
}

Outcome Simulator::run() noexcept { return advance_to(std::numeric_limits<double>::infinity()); }

}  // namespace bipedpbc
