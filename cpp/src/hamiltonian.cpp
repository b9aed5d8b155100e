#include "bipedpbc/hamiltonian.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace bipedpbc {

Status cholesky_factor(const Model& model, const Vec5& q, Mat5& T) noexcept {
  // With P the index reversal, P M P = L L' (ordinary Cholesky), so M = U U' with U = P L P
  // upper triangular, and M^{-1} = U^{-T} U^{-1}: T = U^{-T} = P L^{-T} P is lower triangular.
  const Eigen::LLT<Mat5> llt(model.mass_matrix(q).reverse());
  if (llt.info() != Eigen::Success) return Status::kNotPositiveDefinite;
  const Mat5 Linv = llt.matrixL().solve(Mat5::Identity());
  T = Linv.transpose().reverse();
  return T.allFinite() ? Status::kOk : Status::kNotFinite;
}

namespace {

// dT and S for a form whose T is already set.
void complete_form(const Model& model, const Vec5& q, const Vec5& p, PhForm& f) noexcept {
  std::array<Mat5, 4> dM;
  model.mass_matrix_partials(q, dM);
  // d(M^{-1}) = dT T' + T dT' = -M^{-1} dM M^{-1}. With X = T^{-1} dT (lower triangular):
  // X + X' = -T' dM T, so X is its strict lower part plus half its diagonal, and dT = T X.
  Mat5 JT = Mat5::Zero();
  for (int i = 0; i < 4; ++i) {
    const Mat5 W = -f.T.transpose() * dM[i] * f.T;
    Mat5 X = W.triangularView<Eigen::StrictlyLower>();
    X.diagonal() = 0.5 * W.diagonal();
    f.dT[i] = f.T * X;
    // column i of J is dT_i' p0 = X' p; J T = sum_i J[:, i] T[i, :]
    JT.noalias() += (X.transpose() * p) * f.T.row(i);
  }
  f.S = JT - JT.transpose();
}

}  // namespace

PhForm ph_form(const Model& model, const Vec5& q, const Vec5& p) noexcept {
  PhForm f;
  f.grad_V = model.gravity_vector(q);
  f.status = cholesky_factor(model, q, f.T);
  if (f.status == Status::kOk) complete_form(model, q, p, f);
  return f;
}

PhForm ph_form_from_velocity(const Model& model, const Vec5& q, const Vec5& dq, Vec5& p) noexcept {
  PhForm f;
  f.grad_V = model.gravity_vector(q);
  f.status = cholesky_factor(model, q, f.T);
  if (f.status != Status::kOk) return f;
  p = f.T.triangularView<Eigen::Lower>().solve(dq);
  complete_form(model, q, p, f);
  return f;
}

PhPartition partition(const PhForm& f) noexcept {
  PhPartition r;
  r.T_aa = f.T.topLeftCorner<4, 4>();
  r.T_au = f.T.block<1, 4>(4, 0).transpose();
  r.t_uu = f.T(4, 4);
  r.S_aa = f.S.topLeftCorner<4, 4>();
  r.S_au = f.S.block<4, 1>(0, 4);
  return r;
}

Vec5 momenta(const Model& model, const Vec5& q, const Vec5& dq) noexcept {
  Mat5 T;
  if (cholesky_factor(model, q, T) != Status::kOk) return Vec5::Constant(std::nan(""));
  return T.triangularView<Eigen::Lower>().solve(dq);
}

Status ph_dynamics(const Model& model, const Vec5& q, const Vec5& p, const Vec4& u, Vec5& dq,
                   Vec5& dp) noexcept {
  const PhForm f = ph_form(model, q, p);
  if (f.status != Status::kOk) return f.status;
  dq = f.T * p;
  dp = -f.T.transpose() * f.grad_V + f.S * p;
  dp.head<4>() += f.T.topLeftCorner<4, 4>().transpose() * u;
  return (dq.allFinite() && dp.allFinite()) ? Status::kOk : Status::kNotFinite;
}

}  // namespace bipedpbc
