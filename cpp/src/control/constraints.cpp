#include "bipedpbc/constraints.hpp"

#include <cmath>

namespace bipedpbc {
namespace {

constexpr double kBinomial6[7] = {1, 6, 15, 20, 15, 6, 1};
constexpr double kBinomial5[6] = {1, 5, 10, 10, 5, 1};
constexpr double kBinomial4[5] = {1, 4, 6, 4, 1};

}  // namespace

template <int N>
BasicBezierValue<N> bezier(const BasicBezierCoefficients<N>& a, double s) noexcept {
  // Powers of s and (1 - s) once; derivatives through the differences of the coefficients.
  double sp[7], rp[7];
  sp[0] = rp[0] = 1.0;
  for (int k = 1; k <= 6; ++k) {
    sp[k] = sp[k - 1] * s;
    rp[k] = rp[k - 1] * (1.0 - s);
  }
  BasicBezierValue<N> b;
  b.value.setZero();
  b.d1.setZero();
  b.d2.setZero();
  for (int k = 0; k <= 6; ++k) b.value += a.col(k) * (kBinomial6[k] * sp[k] * rp[6 - k]);
  for (int k = 0; k <= 5; ++k) b.d1 += (a.col(k + 1) - a.col(k)) * (6.0 * kBinomial5[k] * sp[k] * rp[5 - k]);
  for (int k = 0; k <= 4; ++k)
    b.d2 += (a.col(k + 2) - 2.0 * a.col(k + 1) + a.col(k)) * (30.0 * kBinomial4[k] * sp[k] * rp[4 - k]);
  return b;
}

template <int N>
void BasicVirtualConstraints<N>::desired(double theta, Outputs& hd, Outputs& dhd, Outputs& ddhd) const noexcept {
  const double span = theta_minus - theta_plus;
  const BasicBezierValue<N> b = bezier<N>(alpha, (theta - theta_plus) / span);
  hd = b.value;
  dhd = b.d1 / span;
  ddhd = b.d2 / (span * span);
}

template <int N>
BasicOutputPolynomial<N>::BasicOutputPolynomial(const BasicVirtualConstraints<N>& c) noexcept
    : theta_plus(c.theta_plus), inv_span(1.0 / (c.theta_minus - c.theta_plus)) {
  // sum_k alpha_k C(6,k) s^k (1-s)^(6-k) = sum_m C(6,m) (Delta^m alpha)_0 s^m, with the forward
  // differences (Delta^m alpha)_0 = sum_k (-1)^(m-k) C(m,k) alpha_k.
  constexpr int n = kBezierDegree;
  double binomial[n + 1][n + 1] = {};
  for (int m = 0; m <= n; ++m) {
    binomial[m][0] = binomial[m][m] = 1.0;
    for (int k = 1; k < m; ++k) binomial[m][k] = binomial[m - 1][k - 1] + binomial[m - 1][k];
  }
  for (int m = 0; m <= n; ++m) {
    VecN<N - 1> d = VecN<N - 1>::Zero();
    for (int k = 0; k <= m; ++k) d += ((m - k) % 2 ? -1.0 : 1.0) * binomial[m][k] * c.alpha.col(k);
    p0.col(m) = binomial[n][m] * d;
  }
  for (int k = 0; k < n; ++k) p1.col(k) = (k + 1) * inv_span * p0.col(k + 1);
  for (int k = 0; k < n - 1; ++k) p2.col(k) = (k + 1) * inv_span * p1.col(k + 1);
}

template <int N>
double BasicVirtualConstraints<N>::relabel_mismatch() const noexcept {
  return (alpha.col(0) - relabel_actuated<N - 1>(alpha.col(6))).cwiseAbs().maxCoeff();
}

template <int N>
ConstraintProblem BasicVirtualConstraints<N>::check() const noexcept {
  if (!alpha.allFinite()) return ConstraintProblem::kAlphaNotFinite;
  if (!std::isfinite(theta_plus) || !std::isfinite(theta_minus)) return ConstraintProblem::kThetaNotFinite;
  if (!(theta_minus > theta_plus)) return ConstraintProblem::kThetaNotIncreasing;
  if (relabel_mismatch() > 1e-9) return ConstraintProblem::kNotRelabelled;
  return ConstraintProblem::kNone;
}

const char* to_string(ConstraintProblem p) noexcept {
  switch (p) {
    case ConstraintProblem::kAlphaNotFinite: return "alpha contains NaN or Inf";
    case ConstraintProblem::kThetaNotFinite: return "theta+ or theta- is not finite";
    case ConstraintProblem::kThetaNotIncreasing: return "theta- must be greater than theta+";
    case ConstraintProblem::kNotRelabelled: return "alpha_0 must be the relabelled alpha_6";
    case ConstraintProblem::kNone: break;
  }
  return "";
}

template BasicBezierValue<3> bezier<3>(const BasicBezierCoefficients<3>&, double) noexcept;
template BasicBezierValue<5> bezier<5>(const BasicBezierCoefficients<5>&, double) noexcept;
template BasicBezierValue<7> bezier<7>(const BasicBezierCoefficients<7>&, double) noexcept;
template struct BasicVirtualConstraints<3>;
template struct BasicVirtualConstraints<5>;
template struct BasicVirtualConstraints<7>;
template struct BasicOutputPolynomial<3>;
template struct BasicOutputPolynomial<5>;
template struct BasicOutputPolynomial<7>;

}  // namespace bipedpbc
