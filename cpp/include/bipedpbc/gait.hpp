#pragma once
// A gait: its virtual constraints (constraints.hpp: alpha, theta+, theta-) with the design
// metadata, the robot it was designed for and its file (docs/files.md). Full library.
#include <string>

#include "bipedpbc/constraints.hpp"
#include "bipedpbc/errors.hpp"
#include "bipedpbc/model.hpp"

namespace bipedpbc {

struct Gait : VirtualConstraints {
  // Design metadata: what the gait was designed for and what the design achieved.
  double period = 0.0;       ///< step period T on the orbit, s
  double step_length = 0.0;  ///< step length S, m
  std::string description;
  Parameters parameters;     ///< the robot the gait was designed for
  std::string design_json = "{}";  ///< free-form design record (optimizer, constraint margins)

  /// Throws Error naming the inconsistency: a ConstraintProblem (non-finite values, theta- <=
  /// theta+, alpha_0 not the relabelled alpha_6), negative period or length, invalid parameters.
  void validate() const;
  /// Throws Error if the gait does not fit `model`: swing foot not on the ground at theta-,
  /// theta+ not theta of the relabelled pre-impact configuration (tolerance `tol`).
  void check_against(const Model& model, double tol = 1e-6) const;

  static Gait load(const std::string& path);
  /// Parse the JSON text of a gait file: every error is an Error naming what is wrong (and the
  /// line and column for malformed JSON).
  static Gait from_json(const std::string& text);
  std::string to_json() const;
  /// Writes the file whole or not at all (Error naming the cause, the old file kept).
  void save(const std::string& path) const;

 private:
  static Gait read_gait(const std::string& text);
};

/// A point of the zero-dynamics manifold {q_a = h_d(theta(q))}: the configuration with
/// theta(q) = theta, and its first and second derivatives with respect to theta.
template <int N>
struct BasicManifoldPoint {
  VecN<N> q, dq, ddq;
};
using ManifoldPoint = BasicManifoldPoint<kDof>;

/// The manifold point at theta of the constraints `c` on `model` (Model or RobotModel<N>).
template <class M, class C>
BasicManifoldPoint<M::kDof> manifold_point(const M& model, const C& c, double theta) noexcept {
  constexpr int R = M::kDof - 1;  // the torso angle q[R] is not actuated
  VecN<R> hd, dhd, ddhd;
  c.desired(theta, hd, dhd, ddhd);
  BasicManifoldPoint<M::kDof> m;
  m.q << hd, 0.0;
  m.q[R] = theta - model.theta(m.q);  // theta = q_torso + beta(q_a)
  const VecN<M::kDof> grad = model.theta_gradient(m.q);
  // theta(q(theta)) = theta: grad . dq = 1 and grad . ddq + dq' Hess dq = 0, d theta/dq_torso = 1.
  m.dq << dhd, 1.0 - grad.template head<R>().dot(dhd);
  m.ddq << ddhd, 0.0;
  m.ddq[R] = -grad.template head<R>().dot(ddhd) - model.theta_curvature(m.q, m.dq);
  return m;
}

/// The hybrid-invariant gait with free coefficients alpha_2..alpha_6: the pre-impact
/// configuration q- = (alpha_6, q5-) has the swing foot on the ground ahead of the stance foot;
/// theta- = theta(q-), theta+ = theta(relabel(q-)), alpha_0 = relabel(alpha_6), and alpha_1 makes
/// the post-impact velocity tangent to the manifold. Throws Error if no such configuration exists.
Gait make_invariant_gait(const Model& model, const FreeCoefficients& free);

}  // namespace bipedpbc
