#pragma once
// Hybrid simulation of any described biped under a RobotLaw: Simulator's hybrid model (CVODE
// with root-finding for the impacts and the falls, the impact map with relabelling, a sampled or
// continuous controller, an Outcome for every run) on RobotModel<N>. What it leaves to
// Simulator, which runs RABBIT: the real-robot conditions (sensors, motors), disturbances, and
// the hold offset that carries CVODE's history across a control instant; here CVODE restarts at
// every instant of the hold (SimulationOptions::restart_at_samples, the documented alternative).
//
// Falls: a point of the robot other than the feet below the ground, theta below theta+ - margin,
// a stance foot that would pull or slip, a step longer than max_step_factor periods, and the
// swing foot hitting the ground behind the stance foot. Rigid legs (one link each) cannot clear
// the ground at mid-step; for them, as in Grizzle, Abba and Plestan (2001), the swing foot passes
// through it: a touch-down closer than half the gait's step length is scuffing, not an impact.
#include <limits>
#include <string>
#include <vector>

#include "bipedpbc/ode.hpp"
#include "bipedpbc/robot_gait.hpp"
#include "bipedpbc/robot_laws.hpp"
#include "bipedpbc/robot_model.hpp"
#include "bipedpbc/simulator.hpp"

namespace bipedpbc {

template <int N>
class RobotSimulator {
 public:
  using Vec = VecN<N>;
  using VecU = VecN<N - 1>;

  /// The plant and the law are copied. Throws Error for bad options, real-robot conditions
  /// (RABBIT's Simulator has them), a gait that does not fit the plant, or a record that would not
  /// fit in kMaxRecordBytes.
  RobotSimulator(const RobotModel<N>& plant, const RobotLaw<N>& law, const RobotGait<N>& gait,
                 const SimulationOptions& options = {});
  RobotSimulator(const RobotSimulator&) = delete;
  RobotSimulator& operator=(const RobotSimulator&) = delete;

  /// Starts at (q0, dq0) at t = 0. Throws Error if the state is not finite or the swing foot or
  /// the hip starts below the ground.
  void reset(const Vec& q0, const Vec& dq0);
  /// Integrates until the first control (or output) instant at or after t, or until the run
  /// ends. noexcept: failures become the outcome.
  Outcome advance_to(double t) noexcept;
  /// Runs until options.steps impacts, a fall, or a failure.
  Outcome run() noexcept { return advance_to(std::numeric_limits<double>::infinity()); }

  Outcome outcome() const noexcept { return outcome_; }
  const std::string& reason() const noexcept { return reason_; }
  double time() const noexcept { return t_; }
  const Vec& q() const noexcept { return q_; }
  const Vec& dq() const noexcept { return dq_; }
  int steps_completed() const noexcept { return static_cast<int>(steps_.size()); }
  const std::vector<BasicStepRecord<N>>& steps() const noexcept { return steps_; }
  const BasicTrajectory<N>& trajectory() const noexcept { return traj_; }
  /// The samples recorded so far, moved out; the record starts again empty.
  BasicTrajectory<N> take_trajectory() noexcept {
    BasicTrajectory<N> out = std::move(traj_);
    traj_ = BasicTrajectory<N>{};
    return out;
  }
  const RunStats& stats() const noexcept { return stats_; }
  long solver_steps() const noexcept { return solver_.steps(); }
  long rhs_evaluations() const noexcept { return solver_.rhs_evaluations(); }
  long solver_restarts() const noexcept { return solver_.resets(); }

 private:
  struct Callbacks;
  bool sample_control() noexcept;            // u at (q_, dq_); false (and the outcome) on failure
  bool rate(const double* x, double* dx) noexcept;
  void handle_root(const int* which) noexcept;
  void apply_impact() noexcept;
  bool check_contact() noexcept;
  void record(double lyapunov) noexcept;
  void end(Outcome o, std::string reason) noexcept;
  bool continuous() const noexcept { return opt_.control_period == 0.0; }

  static constexpr int kBody = RobotModel<N>::kPoints - 2;  // the points but the two feet
  static constexpr int kRoots = 1 + kBody + 3;  // swing foot, body points, theta, normal force, friction
  static_assert(kRoots <= kMaxRoots, "more root functions than OdeSolver takes");

  RobotModel<N> plant_;
  RobotLaw<N> law_;
  SimulationOptions opt_;
  double nominal_period_, theta_plus_, scuff_length_;
  OdeSolver solver_;
  std::vector<std::string> body_names_;  // the names of the body points' roots
  double t_ = 0.0, t_step_start_ = 0.0, t_next_ = 0.0, foot_x_ = 0.0;
  long sample_index_ = 0;
  bool restart_ = true;  // CVODE restarts before the next step: the state or the torque jumped
  Vec q_ = Vec::Zero(), dq_ = Vec::Zero();
  VecU u_ = VecU::Zero();
  double lyapunov_ = 0.0;
  RunStats stats_;
  Outcome outcome_ = Outcome::kRunning;
  std::string reason_;
  std::vector<BasicStepRecord<N>> steps_;
  BasicTrajectory<N> traj_;
};

extern template class RobotSimulator<3>;
extern template class RobotSimulator<5>;
extern template class RobotSimulator<7>;

}  // namespace bipedpbc
