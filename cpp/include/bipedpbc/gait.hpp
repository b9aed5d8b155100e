#pragma once
// Virtual constraints: degree-6 Bezier polynomials h_d(theta) in the phase
// s = (theta - theta+) / (theta- - theta+), and the gait that holds them (coefficients alpha,
// theta+ and theta-, design metadata). The file format is documented in docs/files.md.
#include <string>

#include "bipedpbc/model.hpp"

namespace bipedpbc {

inline constexpr int kBezierDegree = 6;
using BezierCoefficients = Eigen::Matrix<double, kActuated, kBezierDegree + 1>;  ///< alpha, columns alpha_0..alpha_6
using FreeCoefficients = Eigen::Matrix<double, kActuated, kBezierDegree - 1>;    ///< alpha_2..alpha_6

/// Value and first two derivatives with respect to s of b(s) = sum_k alpha_k C(6,k) s^k (1-s)^(6-k).
struct BezierValue {
  VecU value, d1, d2;
};
BezierValue bezier(const BezierCoefficients& alpha, double s) noexcept;

struct Gait {
  BezierCoefficients alpha = BezierCoefficients::Zero();
  double theta_plus = 0.0;   ///< theta right after an impact (start of the step)
  double theta_minus = 0.0;  ///< theta right before an impact (end of the step), > theta_plus
  // Design metadata: what the gait was designed for and what the design achieved.
  double period = 0.0;       ///< step period T on the orbit, s
  double step_length = 0.0;  ///< step length S, m
  std::string description;
  Parameters parameters;     ///< the robot the gait was designed for
  std::string design_json = "{}";  ///< free-form design record (optimizer, constraint margins)

  /// Throws Error naming the inconsistency: non-finite values, theta- <= theta+, alpha_0 not the
  /// relabelled alpha_6, invalid parameters.
  void validate() const;
  /// Throws Error if the gait does not fit `model`: swing foot not on the ground at theta-,
  /// theta+ not theta of the relabelled pre-impact configuration (tolerance `tol`).
  void check_against(const Model& model, double tol = 1e-6) const;

  double phase(double theta) const noexcept { return (theta - theta_plus) / (theta_minus - theta_plus); }
  /// h_d(theta) and its first and second derivatives with respect to theta.
  void desired(double theta, VecU& hd, VecU& dhd, VecU& ddhd) const noexcept;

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
struct ManifoldPoint {
  VecQ q, dq, ddq;
};
ManifoldPoint manifold_point(const Model& model, const Gait& gait, double theta) noexcept;

/// The hybrid-invariant gait with free coefficients alpha_2..alpha_6: the pre-impact
/// configuration q- = (alpha_6, q5-) has the swing foot on the ground ahead of the stance foot;
/// theta- = theta(q-), theta+ = theta(relabel(q-)), alpha_0 = relabel(alpha_6), and alpha_1 makes
/// the post-impact velocity tangent to the manifold. Throws Error if no such configuration exists.
Gait make_invariant_gait(const Model& model, const FreeCoefficients& free);

}  // namespace bipedpbc
