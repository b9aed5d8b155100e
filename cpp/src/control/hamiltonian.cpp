#include "bipedpbc/hamiltonian.hpp"

#include <cmath>

namespace bipedpbc {

namespace {

// A X for the constant angle map A, column by column.
MatQ angles(const MatQ& X) noexcept {
  MatQ AX;
  for (int c = 0; c < kDof; ++c) AX.col(c) = Model::angles(X.col(c));
  return AX;
}

// dT and S for a form whose T is already set, from Sd = Model::sine_weights. M = A' M_phi A
// (A the constant angle map, phi = A q) and dM/dq_i = A' dM_phi/dq_i A with
// dM_phi/dq_i = Sd D_i - D_i Sd and D_i = diag(A e_i): products with A only.
//
// d(M^{-1}) = dT T' + T dT' = -M^{-1} dM M^{-1}. With X = T^{-1} dT (lower triangular):
// X + X' = W = -T' dM T, so X = tri(W), its strict lower part plus half its diagonal, and dT = T X.
// W without dM: with B = A T and R = Sd B (so B' Sd = -R'), -T' dM_i T = -B' (Sd D_i - D_i Sd) B
// = K_i + K_i', K_i = B' D_i R = sum_j A_ji b_j r_j' (b_j, r_j the rows j of B and R). Column i
// of A has A_ji = -1 at j = 0, 1 (i = 0), -1 at j = 3, 4 (i = 1), +1 at j = 0 (i = 2) and +1 at
// j = 4 (i = 3), so with P_j = b_j r_j' + r_j b_j':
//   W_0 = -(P_0 + P_1),  W_1 = -(P_3 + P_4),  W_2 = P_0,  W_3 = P_4.
// (These are the columns of A hard-coded in Model::angles(); the tests check dT against finite
// differences.) The torso's row j = 2 never enters: only the rows j = 0, 1, 3, 4 are kept.
constexpr int kLinks = 4;
constexpr int kLinkRow[kLinks] = {0, 1, 3, 4};
using LinkRows = Eigen::Matrix<double, kLinks, kDof>;

// b, r: the rows j = 0, 1, 3, 4 of A T and of Sd A T (written where they are kept: a PhRate's).
void link_rows(const MatQ& Sd, const MatQ& T, LinkRows& b, LinkRows& r) noexcept {
  const MatQ AT = angles(T);
  LinkRows Sd_links;
  for (int k = 0; k < kLinks; ++k) {
    b.row(k) = AT.row(kLinkRow[k]);
    Sd_links.row(k) = Sd.row(kLinkRow[k]);
  }
  r.noalias() = Sd_links * AT;
}

// tri(sum_k w_k P_k) for weights w over the rows kept: only the lower triangle is formed.
MatQ tri_of_sum(const LinkRows& b_rows, const LinkRows& r, const Eigen::Matrix<double, kLinks, 1>& w) noexcept {
  const LinkRows bw = w.asDiagonal() * b_rows;
  MatQ X;
#pragma GCC unroll 5
  for (int b = 0; b < kDof; ++b) {
#pragma GCC unroll 5
    for (int a = 0; a < b; ++a) X(a, b) = 0.0;
#pragma GCC unroll 5
    for (int a = b; a < kDof; ++a) {
      double y = 0.0;
#pragma GCC unroll 4
      for (int k = 0; k < kLinks; ++k) y += bw(k, a) * r(k, b) + r(k, a) * bw(k, b);
      X(a, b) = a == b ? 0.5 * y : y;
    }
  }
  return X;
}

// X_i = T^{-1} dT/dq_i: W_i's weights over the rows j = 0, 1, 3, 4 are column i of A.
using Partials = std::array<MatQ, kActuated>;
Partials partials(const LinkRows& b, const LinkRows& r) noexcept {
  using W = Eigen::Matrix<double, kLinks, 1>;
  return {tri_of_sum(b, r, W(-1, -1, 0, 0)), tri_of_sum(b, r, W(0, 0, -1, -1)), tri_of_sum(b, r, W(1, 0, 0, 0)),
          tri_of_sum(b, r, W(0, 0, 0, 1))};
}

// The links' rates w_j = sum_i A_ji dq_i, but for q5's: sum_i X_i dq_i = tri(sum_j w_j P_j).
Eigen::Matrix<double, kLinks, 1> link_rates(const VecQ& dq) noexcept {
  return {dq[2] - dq[0], -dq[0], -dq[1], dq[3] - dq[1]};
}

// J with column i = dT_i' p0 = X_i' p (p0 = T^{-T} p), S = skew_product(J, T). X_i' p = sum_j A_ji Q_j
// with Q_j = tri(P_j)' p, i.e. Q_j(b) = sum_{a >= b} h_ab P_j(a, b) p_a (h = 1/2 on the diagonal)
// = r_j(b) beta_j(b) + b_j(b) (rho_j(b) - r_j(b) p_b), beta_j and rho_j the suffix sums
// sum_{a >= b} b_j(a) p_a and sum_{a >= b} r_j(a) p_a: no X_i is formed.
Eigen::Matrix<double, kDof, kActuated> gyroscopic_factor(const LinkRows& b_rows, const LinkRows& r, const VecQ& p) noexcept {
  LinkRows Q;  // row k: Q_j, the links side by side
  Eigen::Matrix<double, kLinks, 1> beta = Eigen::Matrix<double, kLinks, 1>::Zero(), rho = beta;
#pragma GCC unroll 5
  for (int b = kDof - 1; b >= 0; --b) {
    const Eigen::Matrix<double, kLinks, 1> rb = r.col(b) * p[b];
    beta += b_rows.col(b) * p[b];
    rho += rb;
    Q.col(b) = r.col(b).cwiseProduct(beta) + b_rows.col(b).cwiseProduct(rho - rb);
  }
  Eigen::Matrix<double, kDof, kActuated> J;
  J.col(0) = -(Q.row(0) + Q.row(1)).transpose();
  J.col(1) = -(Q.row(2) + Q.row(3)).transpose();
  J.col(2) = Q.row(0).transpose();
  J.col(3) = Q.row(3).transpose();
  return J;
}

// T X for lower triangular T and X.
MatQ lower_product(const MatQ& T, const MatQ& X) noexcept {
  MatQ Y;
#pragma GCC unroll 5
  for (int b = 0; b < kDof; ++b) {
#pragma GCC unroll 5
    for (int a = 0; a < b; ++a) Y(a, b) = 0.0;
#pragma GCC unroll 5
    for (int a = b; a < kDof; ++a) {
      double y = 0.0;
#pragma GCC unroll 5
      for (int c = b; c <= a; ++c) y += T(a, c) * X(c, b);
      Y(a, b) = y;
    }
  }
  return Y;
}

void complete_form(const MatQ& Sd, const VecQ& p, PhForm& f) noexcept {
  LinkRows b, r;
  link_rows(Sd, f.T, b, r);
  f.S = skew_product<kDof>(gyroscopic_factor(b, r, p), f.T);
  const Partials X = partials(b, r);
  for (int i = 0; i < kActuated; ++i) f.dT[i] = lower_product(f.T, X[i]);  // dT_i = T X_i
}

}  // namespace

Status cholesky_factor(const Model& model, const VecQ& q, MatQ& T) noexcept {
  return inverse_cholesky_factor(model.mass_matrix(q), T);
}

namespace {
constexpr unsigned kPhTerms = ModelTerms::kMass | ModelTerms::kSineWeights | ModelTerms::kGravity;
}

Status ph_form(const Model& model, const VecQ& q, const VecQ& p, PhForm& f) noexcept {
  const ModelTerms m = model.terms(q, VecQ::Zero(), kPhTerms);
  f.grad_V = m.gravity;
  const Status s = inverse_cholesky_factor(m.M, f.T);
  if (s == Status::kOk) complete_form(m.Sd, p, f);
  return s;
}

Status ph_form_at(const ModelTerms& m, const VecQ& dq, PhForm& f, VecQ& p) noexcept {
  f.grad_V = m.gravity;
  MatQ T_inv;
  const Status s = inverse_cholesky_factor(m.M, f.T, &T_inv);
  if (s != Status::kOk) return s;
  p = lower_times(T_inv, dq);
  complete_form(m.Sd, p, f);
  return Status::kOk;
}

Status ph_rate_at(const ModelTerms& m, const VecQ& dq, PhRate& f, VecQ& p) noexcept {
  f.grad_V = m.gravity;
  const Status s = inverse_cholesky_factor(m.M, f.T, &f.T_inv);
  if (s != Status::kOk) return s;
  p = lower_times(f.T_inv, dq);
  link_rows(m.Sd, f.T, f.b, f.r);
  f.w = link_rates(dq);
  f.J = gyroscopic_factor(f.b, f.r, p);
  return Status::kOk;
}

Status ph_form_from_velocity(const Model& model, const VecQ& q, const VecQ& dq, PhForm& f, VecQ& p) noexcept {
  return ph_form_at(model.terms(q, dq, kPhTerms), dq, f, p);
}

Status momenta(const Model& model, const VecQ& q, const VecQ& dq, VecQ& p) noexcept {
  MatQ T, T_inv;
  const Status s = inverse_cholesky_factor(model.mass_matrix(q), T, &T_inv);
  if (s == Status::kOk) p = lower_times(T_inv, dq);
  return s;
}

Status ph_dynamics(const Model& model, const VecQ& q, const VecQ& p, const VecU& u, VecQ& dq,
                   VecQ& dp) noexcept {
  PhForm f;
  const Status s = ph_form(model, q, p, f);
  if (s != Status::kOk) return s;
  dq = f.T * p;
  dp = -f.T.transpose() * f.grad_V + f.S * p;
  dp.head<kActuated>() += f.T.topLeftCorner<kActuated, kActuated>().transpose() * u;
  return (dq.allFinite() && dp.allFinite()) ? Status::kOk : Status::kNotFinite;
}

}  // namespace bipedpbc
