#pragma once
// Hybrid simulation of the closed-loop walker: CVODE integrates each swing phase of the plant
// (its own, true model) while a controller (with its own, possibly wrong, model) is sampled every
// control_period seconds and its torque held (zero-order hold; control_period = 0: continuous).
// CVODE's root-finding detects the impact and the falls; the impact map and relabelling are
// applied and the integration restarts. Every run ends with an Outcome: never a silent wrong
// trajectory.
//
// Impact guard: g0 = z of the swing foot, direction falling (-1) only, so the lift-off at the
// start of a step (z = 0, rising) is not a hit. A hit with the swing foot ahead of the stance
// foot (x > 0) is an impact; a hit behind it is a fall (the foot scuffs the ground). The
// controller is also sampled right after each impact, since relabelling changes which joint each
// torque drives.
#include <cmath>
#include <string>
#include <vector>

#include "bipedpbc/controllers.hpp"
#include "bipedpbc/hardware.hpp"
#include "bipedpbc/ode.hpp"

namespace bipedpbc {

inline constexpr int kMaxSteps = 100000;           ///< steps a run may ask for
inline constexpr double kMaxRecordBytes = 4.0e9;   ///< what a recorded run may hold (refused up front)

struct SimulationOptions {
  double control_period = 1e-3;  ///< s; 0 = continuous control (u evaluated in the RHS)
  double output_period = 1e-3;   ///< s; sampling of the record under continuous control
  int steps = 20;                ///< stop after this many impacts (1 to kMaxSteps)
  double rtol = 1e-8;            ///< CVODE tolerances (the default holds T and S to ~1e-6)
  double atol = 1e-8;
  double max_step_factor = 3.0;  ///< a step longer than this times the gait period is a fall
  double backward_margin = 0.3;  ///< theta below theta+ - margin: walking backward (rad)
  bool unilateral_contact = true;///< a stance foot that would need to pull on the ground is a fall
  bool enforce_friction = false; ///< friction beyond mu at the stance foot or impact ends the run
  double friction = 0.6;         ///< mu
  bool record = true;            ///< keep the trajectory samples
  int record_every = 1;          ///< keep every k-th sample (the start, the impacts and a fall always)
  /// How CVODE crosses a control instant of the hold. false (default): it keeps its history and
  /// integrates the state minus an offset that absorbs the torque jump to third order (about one
  /// step per 1 ms interval, see docs/simulation.md); true: CVodeReInit at every instant
  /// (order-1 restart, about six steps per interval, less accurate).
  bool restart_at_samples = false;
  /// Real-robot conditions (hardware.hpp; all off by default). They need a sampled controller
  /// (control_period > 0). A motor lag makes the torque vary between instants: CVODE then
  /// restarts at every instant, as with restart_at_samples.
  ActuatorOptions actuators;
  SensingOptions sensing;
  void validate() const;         ///< throws Error naming the bad option
};

/// What a run asked of the robot, over every control instant (and the contact checks there).
struct RunStats {
  double peak_torque = 0.0;          ///< max |u_i| applied, N m
  double peak_friction_ratio = 0.0;  ///< max |F_t| / F_n of the stance foot at the instants
  long samples = 0;                  ///< control instants
  long saturated_samples = 0;        ///< instants with some joint at the torque limit
  double saturated_fraction() const noexcept {
    return samples > 0 ? static_cast<double>(saturated_samples) / static_cast<double>(samples) : 0.0;
  }
};

enum class Outcome { kRunning, kCompleted, kFell, kInvalidImpact, kSolverFailure };
const char* to_string(Outcome o) noexcept;

template <int N>
struct BasicStepRecord {
  int index = 0;              ///< step number, 0 for the first
  double t_start = 0, t_impact = 0;
  double period = 0;          ///< t_impact - t_start
  double length = 0;          ///< swing-foot x at the impact (relative to the stance foot)
  double lyapunov_before = 0; ///< controller Lyapunov value right before the impact
  double lyapunov_after = 0;  ///< ... right after the impact and relabelling
  Vec2 impulse = Vec2::Zero();
  Vec2 liftoff_velocity = Vec2::Zero();
  VecN<N> q_minus = VecN<N>::Zero(), dq_minus = VecN<N>::Zero();
  VecN<N> q_plus = VecN<N>::Zero(), dq_plus = VecN<N>::Zero();
};
using StepRecord = BasicStepRecord<kDof>;

/// Samples at every control instant and at both sides of every impact (q, dq in the labelling of
/// the step they belong to).
template <int N>
struct BasicTrajectory {
  std::vector<double> t;
  std::vector<VecN<N>> q, dq;
  std::vector<VecN<N - 1>> u;
  std::vector<int> step;
  std::vector<double> lyapunov;
  std::vector<double> hip_x;  ///< world x of the hip (the stance foot advances at each impact)
};
using Trajectory = BasicTrajectory<kDof>;

namespace detail {
/// The reason an impact cannot happen ("" if it can): a normal impulse that would pull, an old
/// stance foot that would not lift off, an impulse outside the friction cone (if enforced).
std::string impact_problem(const Vec2& impulse, const Vec2& liftoff_velocity, const SimulationOptions& opt, int step);
/// Whether the stance foot's force F (tangential, normal) is admissible: no pulling on the ground
/// (if unilateral), no slipping (if friction is enforced).
inline bool contact_admissible(const Vec2& F, const SimulationOptions& opt) noexcept {
  return !(opt.unilateral_contact && F.y() < 0) && !(opt.enforce_friction && std::abs(F.x()) > opt.friction * F.y());
}
/// Why a force that is not contact_admissible at time t ends the run, in words.
std::string contact_problem(const Vec2& F, const SimulationOptions& opt, double t);
/// Samples a record of opt.steps steps of about `period` s holds, with margin.
std::size_t record_capacity(const SimulationOptions& opt, double period) noexcept;
/// Throws Error if that record, at `bytes_per_sample`, would exceed kMaxRecordBytes (opt.record).
void check_record_size(const SimulationOptions& opt, double period, double bytes_per_sample);
/// A record of N coordinates: t, q, dq, u, step, lyapunov, hip_x.
template <int N>
inline constexpr double kRecordBytesPerSample = sizeof(double) * (1 + 2 * N + (N - 1) + 2) + sizeof(int);
}  // namespace detail

class Simulator {
 public:
  /// The controller is used, not owned; it must outlive the simulator. Throws Error for bad
  /// options, a gait that does not fit the plant (Gait::check_against), or a record that would
  /// not fit in kMaxRecordBytes.
  Simulator(const Model& plant, const Controller& controller, const SimulationOptions& options = {});

  /// Starts at (q0, dq0) at t = 0 (stance foot at world x = 0). Throws Error if the state is not
  /// finite or the swing foot starts below the ground.
  void reset(const VecQ& q0, const VecQ& dq0);
  /// Integrates until time t (or until the run ends). noexcept: failures become the outcome.
  Outcome advance_to(double t) noexcept;
  /// Runs until the outcome is decided: options.steps impacts, a fall, or a failure.
  Outcome run() noexcept;

  /// Extra joint torques added to the controller's (disturbance input), held until changed.
  void set_disturbance(const VecU& tau) noexcept {
    if (tau != disturbance_) need_reset_ = true;  // the right-hand side changes: restart CVODE
    disturbance_ = tau;
  }

  Outcome outcome() const noexcept { return outcome_; }
  const std::string& reason() const noexcept { return reason_; }
  int solver_flag() const noexcept { return solver_flag_; }
  double time() const noexcept { return t_; }
  const VecQ& q() const noexcept { return q_; }
  const VecQ& dq() const noexcept { return dq_; }
  /// The torque applied at the last control instant (after the actuators: saturated, rate-limited).
  const VecU& u() const noexcept { return u_applied_; }
  /// Peaks and saturation over the run so far.
  const RunStats& stats() const noexcept { return stats_; }
  double stance_foot_x() const noexcept { return foot_x_; }
  int steps_completed() const noexcept { return static_cast<int>(steps_.size()); }
  const std::vector<StepRecord>& steps() const noexcept { return steps_; }
  const Trajectory& trajectory() const noexcept { return traj_; }
  /// The samples recorded so far, moved out (no copy); the record starts again empty.
  Trajectory take_trajectory() noexcept {
    Trajectory out = std::move(traj_);
    traj_ = Trajectory{};
    return out;
  }
  const Controller& controller() const noexcept { return controller_; }
  /// The controller's output at the last control instant (its command and diagnostics, at the
  /// state its sensors showed it).
  const ControlOutput& control() const noexcept { return control_; }
  const SimulationOptions& options() const noexcept { return opt_; }
  long solver_steps() const noexcept { return solver_.steps(); }
  long rhs_evaluations() const noexcept { return solver_.rhs_evaluations(); }
  /// CVODE restarts (CVodeReInit) since construction: the start, impacts, disturbance changes,
  /// and the samples when restart_at_samples or when the hold offset grew too large.
  long solver_restarts() const noexcept { return solver_.resets(); }
  /// Control instants of this run (since reset(), as stats().samples) whose model terms were the
  /// root function's at the same state, completed rather than evaluated again (docs/simulation.md).
  long samples_on_root_terms() const noexcept { return samples_on_root_terms_; }

 private:
  friend struct SimulatorCallbacks;
  enum class Instant { kStart, kGrid, kImpact };
  bool sample_control(Instant when) noexcept;  // the controller through sensors and motors; false on failure
  VecU torque_at(double t) const noexcept { return lag_ ? actuator_.torque(t) : u_applied_; }
  void record() noexcept { record(control_.lyapunov); }
  void record_sample() noexcept {  // a control instant or output point: every record_every-th
    if (sample_index_ % opt_.record_every == 0) record();
  }
  void record(double lyapunov) noexcept;  // a sample with this Lyapunov value
  void end(Outcome o, std::string reason) noexcept;
  bool plant_rate(const VecX& x, const VecU& u, VecX& dx) noexcept;  // dx = f(x, u + disturbance)
  bool check_contact() noexcept;           // contact_admissible at the current state and torque
  bool contact_admissible(const Vec2& stance_force) noexcept;  // no pulling, friction, step length
  bool absorb_torque_jump(const VecU& u_before) noexcept;
  bool root_terms_here() const noexcept;  // root_terms_ are those of (q_, dq_)
  void handle_root(const int* which) noexcept;
  void apply_impact() noexcept;

  Model plant_;
  const Controller& controller_;
  SimulationOptions opt_;
  OdeSolver solver_;
  double nominal_period_;
  Vec2 backward_;  // (sin, cos)(theta_min), theta_min = theta+ - backward_margin
  bool backward_check_;  // |theta_min| < pi/2 (the root function explains)
  double t_ = 0.0, t_next_sample_ = 0.0, t_next_output_ = 0.0, t_step_start_ = 0.0;
  long sample_index_ = 0;
  VecQ q_ = VecQ::Zero(), dq_ = VecQ::Zero();
  ControlOutput control_;  // the controller's last command and its diagnostics
  VecU u_applied_ = VecU::Zero(), disturbance_ = VecU::Zero();
  Sensor sensor_;
  Actuator actuator_;
  bool sensing_, actuating_, lag_;  // which real-robot conditions are on
  // When the controller's model is the plant's and it sees the true state, one evaluation of the
  // model's terms per sample serves the root function, the law and the torque-step absorption
  // (the same bits as three): CVODE stops at each sample, where its root function runs first
  // (it evaluates them for the stance force: with unilateral_contact or enforce_friction).
  bool share_terms_ = false;
  unsigned shared_needs_ = 0;
  // The root function's last terms (bias, Sd, M and its factor) and the state they are of.
  ModelTerms root_terms_;
  VecX root_state_ = VecX::Zero();
  bool root_terms_set_ = false;
  long samples_on_root_terms_ = 0;
  ModelTerms own_terms_;                      // the sample's when the root function's do not fit
  const ModelTerms* sample_terms_ = nullptr;  // the terms of (q_, dq_) now, or null
  RunStats stats_;
  double foot_x_ = 0.0;
  bool need_reset_ = true;
  // Under the hold CVODE integrates y = x - offset(t); offset(t) = c0 + c1 s + c2 s^2 + c3 s^3
  // with s = t - t0, reset to zero at every CVODE restart (simulator.cpp explains it).
  struct HoldOffset {
    VecX c0 = VecX::Zero(), c1 = VecX::Zero(), c2 = VecX::Zero(), c3 = VecX::Zero();
    double t0 = 0.0;
    VecX value(double t) const noexcept { const double s = t - t0; return c0 + s * (c1 + s * (c2 + s * c3)); }
    VecX rate(double t) const noexcept { const double s = t - t0; return c1 + s * (2 * c2 + (3 * s) * c3); }
    double rounding_scale(double t) const noexcept {  // largest sum of the terms' sizes in value(t)
      const double s = std::abs(t - t0);
      return (c0.cwiseAbs() + s * (c1.cwiseAbs() + s * (c2.cwiseAbs() + s * c3.cwiseAbs()))).maxCoeff();
    }
  } offset_;
  bool started_ = false;  // reset() has given the start state
  Outcome outcome_ = Outcome::kRunning;
  std::string reason_;
  int solver_flag_ = 0;
  std::vector<StepRecord> steps_;
  Trajectory traj_;
};

}  // namespace bipedpbc
