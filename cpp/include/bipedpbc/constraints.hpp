#pragma once
// Virtual constraints: degree-6 Bezier polynomials h_d(theta) in the phase
// s = (theta - theta+) / (theta- - theta+). What a control law needs of a gait, and nothing else:
// coefficients in memory, no text (the full library's Gait adds the file, the design record and
// the robot it was designed for). Written for a robot with N coordinates (N - 1 outputs);
// VirtualConstraints is RABBIT's (N = 5). Compiled for N = 3, 5, 7 (constraints.cpp).
#include "bipedpbc/types.hpp"

namespace bipedpbc {

inline constexpr int kBezierDegree = 6;
template <int N>
using BasicBezierCoefficients = Eigen::Matrix<double, N - 1, kBezierDegree + 1>;  ///< columns alpha_0..alpha_6
using BezierCoefficients = BasicBezierCoefficients<kDof>;
using FreeCoefficients = Eigen::Matrix<double, kActuated, kBezierDegree - 1>;    ///< alpha_2..alpha_6

/// Value and first two derivatives with respect to s of b(s) = sum_k alpha_k C(6,k) s^k (1-s)^(6-k).
template <int N>
struct BasicBezierValue {
  VecN<N - 1> value, d1, d2;
};
using BezierValue = BasicBezierValue<kDof>;
template <int N>
BasicBezierValue<N> bezier(const BasicBezierCoefficients<N>& alpha, double s) noexcept;

/// The relabelling of the actuated coordinates at an impact: the legs swap (each stance joint
/// with its swing mirror, the pairs (0, 1), (2, 3), ...).
template <int R>
Eigen::Matrix<double, R, 1> relabel_actuated(const Eigen::Matrix<double, R, 1>& a) noexcept {
  static_assert(R % 2 == 0, "the actuated joints come in stance / swing pairs");
  Eigen::Matrix<double, R, 1> r;
  for (int i = 0; i < R; i += 2) {
    r[i] = a[i + 1];
    r[i + 1] = a[i];
  }
  return r;
}

/// What is wrong with a set of virtual constraints (kNone: nothing).
enum class ConstraintProblem {
  kNone = 0,
  kAlphaNotFinite,       ///< alpha contains NaN or Inf
  kThetaNotFinite,       ///< theta+ or theta- is not finite
  kThetaNotIncreasing,   ///< theta- <= theta+: theta must increase over a forward step
  kNotRelabelled,        ///< alpha_0 is not the relabelled alpha_6: the post-impact state is off the gait
};

/// The rule, in a few words ("" for kNone).
const char* to_string(ConstraintProblem p) noexcept;

template <int N>
struct BasicVirtualConstraints {
  using Outputs = VecN<N - 1>;
  BasicBezierCoefficients<N> alpha = BasicBezierCoefficients<N>::Zero();
  double theta_plus = 0.0;   ///< theta right after an impact (start of the step)
  double theta_minus = 0.0;  ///< theta right before an impact (end of the step), > theta_plus

  /// The first rule the constraints break (tolerance 1e-9 rad on the relabelling).
  ConstraintProblem check() const noexcept;
  /// |alpha_0 - relabel(alpha_6)|, rad (the relabelling rule's measure).
  double relabel_mismatch() const noexcept;
  double phase(double theta) const noexcept { return (theta - theta_plus) / (theta_minus - theta_plus); }
  /// h_d(theta) and its first and second derivatives with respect to theta.
  void desired(double theta, Outputs& hd, Outputs& dhd, Outputs& ddhd) const noexcept;
};
using VirtualConstraints = BasicVirtualConstraints<kDof>;

/// h_d(theta) as a control step evaluates it: the Bezier polynomials rewritten in the powers of
/// the phase s once, so that h_d, h_d' and h_d'' are three Horner sums (a fraction of the
/// Bernstein sums of desired()). A law builds it from its constraints when it is set up; it
/// agrees with BasicVirtualConstraints::desired to rounding.
template <int N>
struct BasicOutputPolynomial {
  using Outputs = VecN<N - 1>;
  Eigen::Matrix<double, N - 1, kBezierDegree + 1> p0 = decltype(p0)::Zero();  ///< h_d = sum_k p0_k s^k
  Eigen::Matrix<double, N - 1, kBezierDegree> p1 = decltype(p1)::Zero();      ///< h_d' = sum_k p1_k s^k
  Eigen::Matrix<double, N - 1, kBezierDegree - 1> p2 = decltype(p2)::Zero();  ///< h_d'' = sum_k p2_k s^k
  double theta_plus = 0.0, inv_span = 0.0;

  BasicOutputPolynomial() noexcept = default;
  explicit BasicOutputPolynomial(const BasicVirtualConstraints<N>& c) noexcept;
  /// h_d(theta) and its first and second derivatives with respect to theta.
  void desired(double theta, Outputs& hd, Outputs& dhd, Outputs& ddhd) const noexcept {
    const double s = (theta - theta_plus) * inv_span;
    hd = p0.col(kBezierDegree);
    for (int k = kBezierDegree - 1; k >= 0; --k) hd = hd * s + p0.col(k);
    dhd = p1.col(kBezierDegree - 1);
    for (int k = kBezierDegree - 2; k >= 0; --k) dhd = dhd * s + p1.col(k);
    ddhd = p2.col(kBezierDegree - 2);
    for (int k = kBezierDegree - 3; k >= 0; --k) ddhd = ddhd * s + p2.col(k);
  }
};
using OutputPolynomial = BasicOutputPolynomial<kDof>;

extern template struct BasicVirtualConstraints<3>;
extern template struct BasicVirtualConstraints<5>;
extern template struct BasicVirtualConstraints<7>;
extern template struct BasicOutputPolynomial<3>;
extern template struct BasicOutputPolynomial<5>;
extern template struct BasicOutputPolynomial<7>;

}  // namespace bipedpbc
