#include "bipedpbc/robot_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace bipedpbc {

template <int N>
struct RobotSimulator<N>::Callbacks {
  static int rhs(double, const double* x, double* dx, void* user) noexcept {
    return static_cast<RobotSimulator*>(user)->rate(x, dx) ? 0 : -1;
  }
  static int roots(double, const double* x, double* g, void* user) noexcept {
    auto* s = static_cast<RobotSimulator*>(user);
    const Eigen::Map<const Vec> q(x), dq(x + N);
    const auto p = s->plant_.points(q);
    g[0] = p.back().y();  // the swing foot
    for (int i = 0; i < kBody; ++i) g[1 + i] = p[1 + i].y();
    g[1 + kBody] = s->plant_.theta(q) - (s->theta_plus_ - s->opt_.backward_margin);
    g[2 + kBody] = g[3 + kBody] = 1.0;  // positive: no event
    if (s->opt_.unilateral_contact || s->opt_.enforce_friction) {
      VecU u = s->u_;
      if (s->continuous()) {
        typename RobotLaw<N>::Output c;
        if (s->law_.compute(q, dq, c) != Status::kOk) return -1;
        u = c.u;
      }
      Vec ddq;
      if (s->plant_.forward_dynamics(q, dq, u, ddq) != Status::kOk) return -1;
      const Vec2 F = s->plant_.stance_force(q, dq, ddq);
      if (s->opt_.unilateral_contact) g[2 + kBody] = F.y();
      if (s->opt_.enforce_friction) g[3 + kBody] = s->opt_.friction * F.y() - std::abs(F.x());
    }
    return 0;
  }
};

namespace {
SimulationOptions checked(const SimulationOptions& o) {
  o.validate();
  if (o.actuators.any() || o.sensing.any())
    throw Error("simulation: real-robot conditions (actuators, sensing) are simulated for RABBIT (bipedpbc.Simulator) only");
  return o;
}
}  // namespace

template <int N>
RobotSimulator<N>::RobotSimulator(const RobotModel<N>& plant, const RobotLaw<N>& law, const RobotGait<N>& gait,
                                  const SimulationOptions& options)
    : plant_(plant),
      law_(law),
      opt_(checked(options)),
      nominal_period_(gait.period > 0 ? gait.period : 1.0),
      theta_plus_(gait.theta_plus),
      scuff_length_(plant.description().leg_links() == 1 ? 0.5 * gait.step_length : 0.0),
      solver_(2 * N, &Callbacks::rhs, this, OdeOptions{OdeOptions::Method::kAdams, options.rtol, options.atol, 200000, 0.0, 5},
              kRoots, &Callbacks::roots) {
  try {
    gait.check_against(plant);
  } catch (const Error& e) {
    throw Error(std::string("simulation: the gait does not fit the plant: ") + e.what());
  }
  detail::check_record_size(opt_, nominal_period_, detail::kRecordBytesPerSample<N>);
  const std::vector<std::string> names = plant.description().point_names();
  for (int i = 0; i < kBody; ++i) body_names_.push_back(names[1 + i]);
  int falling[kRoots];
  std::fill(falling, falling + kRoots, -1);
  if (solver_.set_root_direction(falling) != Status::kOk)
    throw Error(std::string("simulation: CVODE set-up failed: ") + solver_.last_message());
  steps_.reserve(opt_.steps);
}

template <int N>
void RobotSimulator<N>::reset(const Vec& q0, const Vec& dq0) {
  if (!q0.allFinite() || !dq0.allFinite()) throw Error("simulation: initial state contains NaN or Inf");
  if (plant_.swing_foot(q0).y() < -1e-9 && scuff_length_ == 0.0)
    throw Error("simulation: the swing foot starts below the ground (z = " + std::to_string(plant_.swing_foot(q0).y()) + " m)");
  if (plant_.hip(q0).y() <= 0) throw Error("simulation: the hip starts below the ground");
  t_ = t_step_start_ = 0.0;
  sample_index_ = 0;
  t_next_ = continuous() ? opt_.output_period : opt_.control_period;
  q_ = q0;
  dq_ = dq0;
  foot_x_ = 0.0;
  outcome_ = Outcome::kRunning;
  reason_.clear();
  steps_.clear();
  stats_ = RunStats{};
  traj_ = BasicTrajectory<N>{};
  if (opt_.record) {
    const std::size_t n = detail::record_capacity(opt_, nominal_period_);
    traj_.t.reserve(n); traj_.q.reserve(n); traj_.dq.reserve(n); traj_.u.reserve(n);
    traj_.step.reserve(n); traj_.lyapunov.reserve(n); traj_.hip_x.reserve(n);
  }
  restart_ = true;
  if (sample_control()) record(lyapunov_);
}

template <int N>
void RobotSimulator<N>::end(Outcome o, std::string reason) noexcept {
  outcome_ = o;
  reason_ = std::move(reason);
}

template <int N>
bool RobotSimulator<N>::sample_control() noexcept {
  typename RobotLaw<N>::Output c;
  const Status s = law_.compute(q_, dq_, c);
  if (s != Status::kOk) {
    end(Outcome::kSolverFailure, std::string("controller failed: ") + to_string(s));
    return false;
  }
  u_ = c.u;
  lyapunov_ = c.lyapunov;
  ++stats_.samples;
  stats_.peak_torque = std::max(stats_.peak_torque, u_.cwiseAbs().maxCoeff());
  return true;
}

template <int N>
bool RobotSimulator<N>::rate(const double* x, double* dx) noexcept {
  const Eigen::Map<const Vec> q(x), dq(x + N);
  VecU u = u_;
  if (continuous()) {
    typename RobotLaw<N>::Output c;
    if (law_.compute(q, dq, c) != Status::kOk) return false;
    u = c.u;
  }
  Vec ddq;
  if (plant_.forward_dynamics(q, dq, u, ddq) != Status::kOk) return false;
  Eigen::Map<Vec> velocity(dx), acceleration(dx + N);
  velocity = dq;
  acceleration = ddq;
  return true;
}

template <int N>
void RobotSimulator<N>::record(double lyapunov) noexcept {
  if (!opt_.record) return;
  traj_.t.push_back(t_);
  traj_.q.push_back(q_);
  traj_.dq.push_back(dq_);
  traj_.u.push_back(u_);
  traj_.step.push_back(steps_completed());
  traj_.lyapunov.push_back(lyapunov);
  traj_.hip_x.push_back(foot_x_ + plant_.hip(q_).x());
}

template <int N>
bool RobotSimulator<N>::check_contact() noexcept {
  Vec ddq;
  if (plant_.forward_dynamics(q_, dq_, u_, ddq) != Status::kOk) {
    end(Outcome::kSolverFailure, "plant mass matrix not positive definite");
    return false;
  }
  const Vec2 F = plant_.stance_force(q_, dq_, ddq);
  if (F.y() > 0) stats_.peak_friction_ratio = std::max(stats_.peak_friction_ratio, std::abs(F.x()) / F.y());
  std::string why = detail::contact_admissible(F, opt_) ? std::string() : detail::contact_problem(F, opt_, t_);
  if (why.empty() && t_ - t_step_start_ > opt_.max_step_factor * nominal_period_) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "step %d lasted longer than %.3g s (%.3g x the gait period)", steps_completed(),
                  opt_.max_step_factor * nominal_period_, opt_.max_step_factor);
    why = buf;
  }
  if (why.empty()) return true;
  end(Outcome::kFell, std::move(why));
  return false;
}

template <int N>
void RobotSimulator<N>::handle_root(const int* which) noexcept {
  char buf[200];
  for (int i = 1; i < kRoots; ++i) {
    if (which[i] == 0) continue;
    if (i <= kBody)
      std::snprintf(buf, sizeof buf, "%s below the ground at t = %.4f s in step %d", body_names_[i - 1].c_str(), t_,
                    steps_completed());
    else if (i == kBody + 1)
      std::snprintf(buf, sizeof buf, "walking backward (theta fell below theta+ - margin) at t = %.4f s in step %d", t_,
                    steps_completed());
    else
      std::snprintf(buf, sizeof buf, "stance foot would %s at t = %.4f s in step %d",
                    i == kBody + 2 ? "need to pull on the ground" : "slip (|F_t|/F_n reached mu)", t_, steps_completed());
    record(lyapunov_);
    end(Outcome::kFell, buf);
    return;
  }
  if (which[0] == 0) return;
  const double x = plant_.swing_foot(q_).x();
  if (scuff_length_ > 0 && x < scuff_length_) return;  // rigid legs pass through the ground mid-step
  if (x <= 0.0) {
    std::snprintf(buf, sizeof buf, "swing foot hit the ground behind the stance foot at t = %.4f s in step %d", t_,
                  steps_completed());
    record(lyapunov_);
    end(Outcome::kFell, buf);
    return;
  }
  apply_impact();
}

template <int N>
void RobotSimulator<N>::apply_impact() noexcept {
  BasicStepRecord<N> rec;
  typename RobotLaw<N>::Output now;
  const bool ok_before = law_.compute(q_, dq_, now) == Status::kOk;
  if (ok_before) rec.lyapunov_before = now.lyapunov;
  if (ok_before && continuous()) u_ = now.u;
  record(ok_before ? now.lyapunov : lyapunov_);  // pre-impact side
  rec.index = steps_completed();
  rec.t_start = t_step_start_;
  rec.t_impact = t_;
  rec.period = t_ - t_step_start_;
  rec.length = plant_.swing_foot(q_).x();
  rec.q_minus = q_;
  rec.dq_minus = dq_;
  typename RobotModel<N>::Impact imp;
  if (plant_.impact(q_, dq_, imp) != Status::kOk) {
    end(Outcome::kInvalidImpact, "impact map singular");
    return;
  }
  rec.impulse = imp.impulse;
  rec.liftoff_velocity = imp.liftoff_velocity;
  std::string why = detail::impact_problem(imp.impulse, imp.liftoff_velocity, opt_, rec.index);
  if (!why.empty()) {
    end(Outcome::kInvalidImpact, std::move(why));
    return;
  }
  foot_x_ += rec.length;
  q_ = rec.q_plus = imp.q_plus;
  dq_ = rec.dq_plus = imp.dq_plus;
  t_step_start_ = t_;
  if (!sample_control()) return;  // the relabelled joints get their torques at once
  rec.lyapunov_after = lyapunov_;
  steps_.push_back(rec);
  record(lyapunov_);  // post-impact side
  if (steps_completed() >= opt_.steps) end(Outcome::kCompleted, "completed " + std::to_string(opt_.steps) + " steps");
}

template <int N>
Outcome RobotSimulator<N>::advance_to(double t_target) noexcept {
  const double period = continuous() ? opt_.output_period : opt_.control_period;
  double x[2 * N];
  while (outcome_ == Outcome::kRunning && t_ < t_target) {
    if (restart_) {  // the start, an impact, a new torque: the state or the right-hand side jumped
      if (!check_contact()) break;
      Eigen::Map<Vec> xq(x), xdq(x + N);
      xq = q_;
      xdq = dq_;
      solver_.set_initial_step(1e-3 * period);
      if (solver_.reset(t_, x) != Status::kOk) {
        end(Outcome::kSolverFailure, "CVodeReInit failed");
        break;
      }
      restart_ = false;
    }
    OdeSolver::Result r;
    const Status s = solver_.advance(t_next_, x, t_next_, r);
    t_ = r.t;
    q_ = Eigen::Map<const Vec>(x);
    dq_ = Eigen::Map<const Vec>(x + N);
    if (s != Status::kOk) {
      end(Outcome::kSolverFailure, std::string("CVODE failed (flag ") + std::to_string(r.flag) + "): " + solver_.last_message());
      break;
    }
    if (r.root) {
      // After an impact the state jumped; after scuffing CVODE restarts too, since its root
      // check fails on a swing-foot height that stays near zero right after a crossing.
      handle_root(r.roots_found);
      restart_ = true;
      continue;
    }
    if (t_ < t_next_) continue;
    t_next_ = static_cast<double>(++sample_index_ + 1) * period;
    if (continuous()) {
      typename RobotLaw<N>::Output c;
      if (law_.compute(q_, dq_, c) == Status::kOk) {
        u_ = c.u;
        lyapunov_ = c.lyapunov;
      }
      if (sample_index_ % opt_.record_every == 0) record(lyapunov_);
      if (!check_contact()) break;  // also ends a step that lasts too long
      continue;
    }
    if (!sample_control()) break;
    if (sample_index_ % opt_.record_every == 0) record(lyapunov_);
    restart_ = true;  // the held torque jumped
  }
  return outcome_;
}

template class RobotSimulator<3>;
template class RobotSimulator<5>;
template class RobotSimulator<7>;

}  // namespace bipedpbc
