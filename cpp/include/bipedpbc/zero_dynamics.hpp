#pragma once
// Hybrid zero dynamics of a gait (Westervelt, Grizzle, Koditschek 2003). On the manifold
// q = q(theta), dq = q'(theta) dtheta, the angular momentum about the stance foot is
// sigma = I(theta) dtheta with I = M_5 . q', and dsigma/dt = -G_5 (gravity torque; q5 is cyclic
// and unactuated). So zeta = sigma^2 / 2 obeys dzeta/dtheta = -I G_5, integrated by quadrature:
//   zeta(theta) = zeta+ - W(theta),  W(theta) = int_{theta+}^{theta} I G_5 dtheta.
// The impact maps sigma- to sigma+ = delta sigma-; the restricted Poincare map is
// zeta-_{k+1} = delta^2 zeta-_k - W(theta-), with fixed point zeta-* = -W(theta-) / (1 - delta^2),
// exponentially stable iff 0 < delta^2 < 1; the period is T = int I / sqrt(2 zeta) dtheta.
//
// Written once for any biped: M is Model (RABBIT, with G = Gait) or RobotModel<N> (with
// G = RobotGait<N>); q5 above is the torso angle q[N-1]. ZeroDynamics is RABBIT's.
#include <vector>

#include "bipedpbc/gait.hpp"
#include "bipedpbc/robot_gait.hpp"

namespace bipedpbc {

/// The gait's state at one theta on the periodic orbit.
template <int N>
struct BasicGaitSample {
  double theta = 0, time = 0, dtheta = 0, ddtheta = 0, zeta = 0;
  VecN<N> q, dq, ddq;  ///< configuration, velocity, acceleration (time derivatives)
  VecN<N - 1> u;       ///< joint torques that keep the robot on the gait
  Vec2 stance_force;   ///< ground reaction on the stance foot (tangential, normal), N
  Vec2 swing_foot;     ///< swing-foot position (x, z), m
};
using GaitSample = BasicGaitSample<kDof>;

/// Results of the analysis of the hybrid zero dynamics.
template <int N, class Impact>
struct BasicHzdAnalysis {
  bool periodic = false;      ///< a fixed point exists with theta increasing over the whole step
  double delta2 = 0;          ///< (sigma+/sigma-)^2: derivative of the restricted Poincare map
  double zeta_minus = 0;      ///< fixed point: sigma^2/2 right before the impact
  double zeta_plus = 0;       ///< sigma^2/2 right after the impact
  double w_minus = 0;         ///< W(theta-)
  double zeta_margin = 0;     ///< min over the step of zeta(theta) on the orbit (> 0 for walking)
  double inertia_min = 0;     ///< min over the step of I(theta) = sigma/dtheta (> 0: theta moves with sigma)
  double period = 0;          ///< T, s (0 if not periodic)
  double step_length = 0;     ///< S, m
  double invariance_error = 0;  ///< |h_d'(theta+) - dq_a+/dtheta+|: 0 for a hybrid-invariant gait
  Impact impact;              ///< the impact on the orbit (impulse, lift-off velocity)
  VecN<N> q_minus, dq_minus;  ///< pre-impact state on the orbit
};
using HzdAnalysis = BasicHzdAnalysis<kDof, ImpactResult>;

/// Quadrature panels at the most (64 are accurate to 1e-12; docs/gait.md).
inline constexpr int kMaxPanels = 100000;

template <class M, class G>
class BasicZeroDynamics {
 public:
  static constexpr int kDof = M::kDof;
  using Sample = BasicGaitSample<kDof>;
  using Analysis = BasicHzdAnalysis<kDof, typename M::Impact>;

  /// Analyses `gait` on `model` with `panels` Gauss-Legendre panels (8 nodes each) over the step.
  BasicZeroDynamics(const M& model, const G& gait, int panels = 64);

  const Analysis& analysis() const noexcept { return analysis_; }
  /// One step of the restricted Poincare map: zeta- of the next step from zeta- of this one.
  /// NaN if theta stops before theta- (the robot falls back).
  double poincare_map(double zeta_minus) const noexcept;
  /// zeta(theta) = zeta+ - W(theta) for a step that starts with zeta+.
  double zeta(double theta, double zeta_plus) const noexcept;
  /// I(theta) = sigma / dtheta on the manifold.
  double inertia(double theta) const noexcept;
  /// d^2 theta/dt^2 on the manifold at (theta, dtheta), from the unactuated row of the dynamics.
  double acceleration(double theta, double dtheta) const noexcept;
  /// n samples on the orbit, uniform in theta from theta+ to theta- (both included), n >= 2.
  std::vector<Sample> sample(int n) const;
  /// The state on the orbit at theta.
  Sample sample_at(double theta, double time = 0.0) const noexcept;

  const M& model() const noexcept { return model_; }
  const G& gait() const noexcept { return gait_; }

 private:
  static constexpr int kTorso = kDof - 1;  // the unactuated coordinate
  double integrand_w(double theta) const noexcept;  // I G_torso
  double integrate_w(double a, double b) const noexcept;
  double integrate_time(double a, double b, double zeta_plus) const noexcept;
  M model_;
  G gait_;
  std::vector<double> edges_;   // panel boundaries
  std::vector<double> w_edges_; // W at the boundaries
  Analysis analysis_;
};
using ZeroDynamics = BasicZeroDynamics<Model, Gait>;
template <int N>
using RobotZeroDynamics = BasicZeroDynamics<RobotModel<N>, RobotGait<N>>;

extern template class BasicZeroDynamics<Model, Gait>;
extern template class BasicZeroDynamics<RobotModel<3>, RobotGait<3>>;
extern template class BasicZeroDynamics<RobotModel<5>, RobotGait<5>>;
extern template class BasicZeroDynamics<RobotModel<7>, RobotGait<7>>;

}  // namespace bipedpbc
