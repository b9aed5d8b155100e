#pragma once
// The setup layer: what every front end (Python, the command line, the FMU, the tests) needs to
// set a closed-loop run up, written once. The controllers by name with their gain names and
// default gains (the registry), and the documented start of the case studies. The simulation's
// own defaults live in SimulationOptions (simulator.hpp).
#include <map>
#include <utility>
#include <memory>
#include <string>
#include <vector>

#include "bipedpbc/controllers.hpp"
#include "bipedpbc/robot_gait.hpp"
#include "bipedpbc/zero_dynamics.hpp"

namespace bipedpbc {

// ---- gains -----------------------------------------------------------------------------------

/// Gains by name, each a kActuated x kActuated matrix (a scalar gain k means k I).
using Gains = std::map<std::string, MatU>;

/// The default tuning rate of every law, 1/s: IDA-PBC's R1 = R2 = 200 I (the paper's), and for
/// the output-tracking laws a double pole of the output error at -200 rad/s, so that the error
/// falls 100x in about the same 35 ms of the first step (docs/controllers.md).
inline constexpr double kDefaultRate = 200.0;
/// Pole frequency of the default [6] (PassivityHzd) gains, rad/s.
inline constexpr double kPbcOmega = kDefaultRate;

/// Reduced (output-space) inertia Mbar* = M_aa - M_au M_ua / M_uu (symmetrized), with M the mass
/// matrix at the gait's mid-step configuration q(theta), theta = (theta+ + theta-)/2, of the
/// robot the gait was designed for (gait.parameters). Throws Error for an invalid gait.
MatU mid_step_reduced_inertia(const Gait& gait);
/// The same on any biped: of `model` (Model or RobotModel<N>) at `gait`'s mid-step.
template <class M, class G>
MatN<M::kDof - 1> mid_step_reduced_inertia(const M& model, const G& gait) {
  constexpr int R = M::kDof - 1, u = R;  // the torso angle is the unactuated coordinate
  const VecN<M::kDof> q = manifold_point(model, gait, 0.5 * (gait.theta_plus + gait.theta_minus)).q;
  const MatN<M::kDof> Mq = model.mass_matrix(q);
  MatN<R> reduced;
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < R; ++j) reduced(i, j) = Mq(i, j) - Mq(i, u) * Mq(u, j) / Mq(u, u);
  MatN<R> sym;
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < R; ++j) sym(i, j) = 0.5 * (reduced(i, j) + reduced(j, i));
  return sym;
}

struct PdGains {
  MatU Kp, Kd;
};
/// Gains of the [6] controller, Kp = omega^2 Mbar*, Kd = 2 omega Mbar*, so that near mid-step
/// Mbar ddy + Kd dy + Kp y = 0 has a double pole at -omega. Throws Error unless omega is
/// positive and finite.
PdGains pbc_gains(const Gait& gait, double omega = kPbcOmega);

/// How a law's two gains follow from one tuning rate r (the registry's rate_doc, in code).
enum class GainRule {
  kScaledIdentity,          ///< r I and r I (IDA-PBC's R1 = R2)
  kPolePair,                ///< r^2 I and 2 r I: a double pole of the output error at -r
  kReducedInertiaPolePair,  ///< r^2 Mbar* and 2 r Mbar*: the same near mid-step
};
/// The two gains of `rule` at rate r for R joints; mbar() gives Mbar* when the rule needs it.
template <int R, class Mbar>
std::pair<MatN<R>, MatN<R>> gains_by_rule(GainRule rule, double rate, Mbar&& mbar) {
  const MatN<R> I = MatN<R>::Identity();
  switch (rule) {
    case GainRule::kScaledIdentity: return {rate * I, rate * I};
    case GainRule::kPolePair: return {(rate * rate) * I, (2.0 * rate) * I};
    case GainRule::kReducedInertiaPolePair: {
      const MatN<R> m = mbar();
      return {(rate * rate) * m, (2.0 * rate) * m};
    }
  }
  return {I, I};
}

// ---- the registry ----------------------------------------------------------------------------

/// One control law as the front ends see it.
struct ControllerSpec {
  std::string name;                ///< e.g. "ida-pbc": the --controller value and Controller::name()
  std::string summary;             ///< one line for --help
  std::vector<std::string> gains;  ///< its gain names, e.g. {"R1", "R2"}
  /// Every gain from one tuning rate (1/s): the knob of the gain sweeps. rate_doc says what it
  /// means for this law (e.g. "R1 = R2 = r I").
  std::string rate_doc;
  GainRule rule;
  /// Its gains at `rate` for `gait` (Error unless rate is positive and finite).
  Gains gains_at(const Gait& gait, double rate) const;
  /// Builds the law; `gains` holds every name in `gains`. Throws Error for bad gains.
  std::unique_ptr<Controller> (*make)(const Model& model, const Gait& gait, const Gains& gains);
};

/// The laws the library ships, in a fixed order (the FMU's enumeration follows it).
const std::vector<ControllerSpec>& controller_registry();
/// The law called `name`; throws Error listing the known names.
const ControllerSpec& controller_spec(const std::string& name);
/// The gains of law `name` at tuning rate `rate` (kDefaultRate: its defaults) for `gait`.
Gains controller_gains(const std::string& name, const Gait& gait, double rate = kDefaultRate);
/// Law `name` with its default gains, each overridden by an entry of `gains`. Throws Error for an
/// unknown law or gain name, or gains that are not symmetric positive definite.
std::unique_ptr<Controller> make_controller(const std::string& name, const Model& model, const Gait& gait,
                                            const Gains& gains = {});

/// The default gains of the registry's law `name` on any biped (RobotLaw<N>'s gain1, gain2): its
/// GainRule at tuning rate `rate`. Throws Error for an unknown law or bad rate.
template <int N>
struct RobotGains {
  MatN<N - 1> gain1, gain2;
};
template <int N>
RobotGains<N> robot_gains(const std::string& name, const RobotModel<N>& model, const RobotGait<N>& gait,
                          double rate = kDefaultRate);

// ---- the start of the case studies -----------------------------------------------------------

/// The documented off-orbit start (docs/case_study_1.md): right after an impact at theta+, the
/// joints off the gait by kCaseStudyQOffset (rad) and the velocity kCaseStudyVelocityScale times
/// the orbit's.
inline constexpr double kCaseStudyQOffset[kActuated] = {0.02, -0.02, 0.03, 0.05};
inline constexpr double kCaseStudyVelocityScale = 0.9;

struct State {
  VecQ q, dq;
};
/// (q, dq) on the gait's periodic orbit of `model` at theta.
State orbit_state(const Model& model, const Gait& gait, double theta);
/// The orbit state at theta+ with the joints offset by q_offset and the velocity scaled.
State off_orbit_state(const Model& model, const Gait& gait,
                      const VecU& q_offset = Eigen::Map<const VecU>(kCaseStudyQOffset),
                      double velocity_scale = kCaseStudyVelocityScale);

/// The case studies' start on any biped: the hips off by (0.02, -0.02) rad as RABBIT's, every
/// joint below them by 0.03 (stance) and 0.05 (swing) as RABBIT's knees, the velocity scaled by
/// kCaseStudyVelocityScale.
template <int N>
VecN<N - 1> case_study_offset() noexcept {
  VecN<N - 1> d;
  for (int i = 0; i < N - 1; ++i) d[i] = i < 2 ? kCaseStudyQOffset[i] : kCaseStudyQOffset[2 + i % 2];
  return d;
}
template <int N>
struct RobotState {
  VecN<N> q, dq;
};
template <int N>
RobotState<N> robot_orbit_state(const RobotModel<N>& model, const RobotGait<N>& gait, double theta);
template <int N>
RobotState<N> robot_off_orbit_state(const RobotModel<N>& model, const RobotGait<N>& gait,
                                    const VecN<N - 1>& q_offset = case_study_offset<N>(),
                                    double velocity_scale = kCaseStudyVelocityScale);

}  // namespace bipedpbc
