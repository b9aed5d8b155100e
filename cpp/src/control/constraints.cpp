#include "bipedpbc/constraints.hpp"

#include <cmath>

namespace bipedpbc {
namespace {

constexpr double kBinomial6[7] = {1, 6, 15, 20, 15, 6, 1};
constexpr double kBinomial5[6] = {1, 5, 10, 10, 5, 1};
constexpr double kBinomial4[5] = {1, 4, 6, 4, 1};

}  // namespace

BezierValue bezier(const BezierCoefficients& a, double s) noexcept {
  // Powers of s and (1 - s) once; derivatives through the differences of the coefficients.
  double sp[7], rp[7];
  sp[0] = rp[0] = 1.0;
  for (int k = 1; k <= 6; ++k) {
    sp[k] = sp[k - 1] * s;
    rp[k] = rp[k - 1] * (1.0 - s);
  }
  BezierValue b;
  b.value.setZero();
  b.d1.setZero();
  b.d2.setZero();
  for (int k = 0; k <= 6; ++k) b.value += a.col(k) * (kBinomial6[k] * sp[k] * rp[6 - k]);
  for (int k = 0; k <= 5; ++k) b.d1 += (a.col(k + 1) - a.col(k)) * (6.0 * kBinomial5[k] * sp[k] * rp[5 - k]);
  for (int k = 0; k <= 4; ++k)
    b.d2 += (a.col(k + 2) - 2.0 * a.col(k + 1) + a.col(k)) * (30.0 * kBinomial4[k] * sp[k] * rp[4 - k]);
  return b;
}

void VirtualConstraints::desired(double theta, VecU& hd, VecU& dhd, VecU& ddhd) const noexcept {
  const double span = theta_minus - theta_plus;
  const BezierValue b = bezier(alpha, (theta - theta_plus) / span);
  hd = b.value;
  dhd = b.d1 / span;
  ddhd = b.d2 / (span * span);
}

double VirtualConstraints::relabel_mismatch() const noexcept {
  return (alpha.col(0) - relabel_actuated(alpha.col(6))).cwiseAbs().maxCoeff();
}

ConstraintProblem VirtualConstraints::check() const noexcept {
  if (!alpha.allFinite()) return ConstraintProblem::kAlphaNotFinite;
  if (!std::isfinite(theta_plus) || !std::isfinite(theta_minus)) return ConstraintProblem::kThetaNotFinite;
  if (!(theta_minus > theta_plus)) return ConstraintProblem::kThetaNotIncreasing;
  if (relabel_mismatch() > 1e-9) return ConstraintProblem::kNotRelabelled;
  return ConstraintProblem::kNone;
}

}  // namespace bipedpbc
