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
using LinkCols = Eigen::Matrix<double, kDof, kLinks>;

struct Links {
  LinkCols b, r;  // as columns: the rows j = 0, 1, 3, 4 of A T and of Sd A T
};

Links link_rows(const MatQ& Sd, const MatQ& T) noexcept {
  const MatQ AT = angles(T);
  Links l;
  for (int k = 0; k < kLinks; ++k) l.b.col(k) = AT.row(kLinkRow[k]).transpose();
  // r_j = (Sd A T)_j' = (A T)' Sd(j, :)' = -(A T)' Sd(:, j): Sd is antisymmetric.
  for (int k = 0; k < kLinks; ++k) l.r.col(k).noalias() = -AT.transpose() * Sd.col(kLinkRow[k]);
  return l;
}

// tri(sum_k w_k P_k) for weights w over the rows kept: only the lower triangle is formed.
MatQ tri_of_sum(const Links& l, const Eigen::Matrix<double, kLinks, 1>& w) noexcept {
  const LinkCols bw = l.b * w.asDiagonal();
  MatQ X;
#pragma GCC unroll 5
  for (int b = 0; b < kDof; ++b) {
#pragma GCC unroll 5
    for (int a = 0; a < b; ++a) X(a, b) = 0.0;
#pragma GCC unroll 5
    for (int a = b; a < kDof; ++a) {
      double y = 0.0;
#pragma GCC unroll 4
      for (int k = 0; k < kLinks; ++k) y += bw(a, k) * l.r(b, k) + l.r(a, k) * bw(b, k);
      X(a, b) = a == b ? 0.5 * y : y;
    }
  }
  return X;
}

// X_i = T^{-1} dT/dq_i: W_i's weights over the rows j = 0, 1, 3, 4 are column i of A.
using Partials = std::array<MatQ, kActuated>;
Partials partials(const Links& r) noexcept {
  using W = Eigen::Matrix<double, kLinks, 1>;
  return {tri_of_sum(r, W(-1, -1, 0, 0)), tri_of_sum(r, W(0, 0, -1, -1)), tri_of_sum(r, W(1, 0, 0, 0)),
          tri_of_sum(r, W(0, 0, 0, 1))};
}

// sum_i X_i dq_i = tri(sum_j w_j P_j) with w_j = sum_i A_ji dq_i, the links' rates but for q5's.
MatQ partials_along(const Links& r, const VecQ& dq) noexcept {
  return tri_of_sum(r, Eigen::Matrix<double, kLinks, 1>(dq[2] - dq[0], -dq[0], -dq[1], dq[3] - dq[1]));
}

// S = J T - (J T)' with column i of J = dT_i' p0 = X_i' p (p0 = T^{-T} p), and X_i' p = sum_j A_ji Q_j
// with Q_j = tri(P_j)' p, i.e. Q_j(b) = sum_{a >= b} h_ab P_j(a, b) p_a (h = 1/2 on the diagonal)
// = r_j(b) beta_j(b) + b_j(b) (rho_j(b) - r_j(b) p_b), beta_j and rho_j the suffix sums
// sum_{a >= b} b_j(a) p_a and sum_{a >= b} r_j(a) p_a: no X_i is formed.
MatQ gyroscopic(const Links& l, const MatQ& T, const VecQ& p) noexcept {
  LinkCols Q;
#pragma GCC unroll 4
  for (int k = 0; k < kLinks; ++k) {
    double beta = 0.0, rho = 0.0;
#pragma GCC unroll 5
    for (int b = kDof - 1; b >= 0; --b) {
      const double rb = l.r(b, k) * p[b];
      beta += l.b(b, k) * p[b];
      rho += rb;
      Q(b, k) = l.r(b, k) * beta + l.b(b, k) * (rho - rb);
    }
  }
  Eigen::Matrix<double, kDof, kActuated> J;
  J.col(0) = -(Q.col(0) + Q.col(1));
  J.col(1) = -(Q.col(2) + Q.col(3));
  J.col(2) = Q.col(0);
  J.col(3) = Q.col(3);
  MatQ JT = MatQ::Zero();  // J T = sum_i J[:, i] T[i, :] (T[i, k] = 0 for k > i)
#pragma GCC unroll 4
  for (int i = 0; i < kActuated; ++i)
#pragma GCC unroll 4
    for (int k = 0; k <= i; ++k) JT.col(k) += J.col(i) * T(i, k);
  return JT - JT.transpose();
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
  const Links r = link_rows(Sd, f.T);
  f.S = gyroscopic(r, f.T, p);
  const Partials X = partials(r);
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
  const Links r = link_rows(m.Sd, f.T);
  f.S = gyroscopic(r, f.T, p);
  f.dT_dt = lower_product(f.T, partials_along(r, dq));  // dT/dt = sum_i T X_i dq_i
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
