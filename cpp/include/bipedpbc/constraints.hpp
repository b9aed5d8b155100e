#pragma once
// Virtual constraints: degree-6 Bezier polynomials h_d(theta) in the phase
// s = (theta - theta+) / (theta- - theta+). What a control law needs of a gait, and nothing else:
// coefficients in memory, no text (the full library's Gait adds the file, the design record and
// the robot it was designed for).
#include "bipedpbc/types.hpp"

namespace bipedpbc {

inline constexpr int kBezierDegree = 6;
using BezierCoefficients = Eigen::Matrix<double, kActuated, kBezierDegree + 1>;  ///< alpha, columns alpha_0..alpha_6
using FreeCoefficients = Eigen::Matrix<double, kActuated, kBezierDegree - 1>;    ///< alpha_2..alpha_6

/// Value and first two derivatives with respect to s of b(s) = sum_k alpha_k C(6,k) s^k (1-s)^(6-k).
struct BezierValue {
  VecU value, d1, d2;
};
BezierValue bezier(const BezierCoefficients& alpha, double s) noexcept;

/// The relabelling of the actuated coordinates at an impact: the legs swap.
inline VecU relabel_actuated(const VecU& a) noexcept { return VecU(a[1], a[0], a[3], a[2]); }

/// What is wrong with a set of virtual constraints (kNone: nothing).
enum class ConstraintProblem {
  kNone = 0,
  kAlphaNotFinite,       ///< alpha contains NaN or Inf
  kThetaNotFinite,       ///< theta+ or theta- is not finite
  kThetaNotIncreasing,   ///< theta- <= theta+: theta must increase over a forward step
  kNotRelabelled,        ///< alpha_0 is not the relabelled alpha_6: the post-impact state is off the gait
};

struct VirtualConstraints {
  BezierCoefficients alpha = BezierCoefficients::Zero();
  double theta_plus = 0.0;   ///< theta right after an impact (start of the step)
  double theta_minus = 0.0;  ///< theta right before an impact (end of the step), > theta_plus

  /// The first rule the constraints break (tolerance 1e-9 rad on the relabelling).
  ConstraintProblem check() const noexcept;
  /// |alpha_0 - relabel(alpha_6)|, rad (the relabelling rule's measure).
  double relabel_mismatch() const noexcept;
  double phase(double theta) const noexcept { return (theta - theta_plus) / (theta_minus - theta_plus); }
  /// h_d(theta) and its first and second derivatives with respect to theta.
  void desired(double theta, VecU& hd, VecU& dhd, VecU& ddhd) const noexcept;
};

}  // namespace bipedpbc
