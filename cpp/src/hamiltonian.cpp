#include "bipedpbc/hamiltonian.hpp"

#include <cmath>

namespace bipedpbc {

// Friend of Model (model.hpp): the model terms of the pH form at q from one evaluation of the
// sines and cosines. M = A' M_phi A (A the constant angle map, phi = A q) and
// dM/dq_i = A' dM_phi/dq_i A with dM_phi/dq_i = Sd D_i - D_i Sd, Sd_jk = D_jk sin(phi_j - phi_k)
// (model.cpp) and D_i = diag(A e_i): complete_form() below needs Sd and products with A only.
struct PhFormTerms {
  static void evaluate(const Model& model, const Vec5& q, Mat5& M, Mat5& Sd,
                       Vec5& grad_V) noexcept {
    const Model::Trig t = model.trig(q);
    M = model.mass_matrix_at(t);
    Sd = model.sine_weights(t);
    grad_V = model.gravity_vector_at(t);
  }
  /// A X, column by column.
  static Mat5 angles(const Mat5& X) noexcept {
    Mat5 AX;
    for (int c = 0; c < 5; ++c) AX.col(c) = Model::angles(X.col(c));
    return AX;
  }
};

namespace {

// T from M. With P the index reversal, P M P = L L' (ordinary Cholesky), so M = U U' with
// U = P L P upper triangular, and M^{-1} = U^{-T} U^{-1}: T = U^{-T} is lower triangular.
// U is computed directly (Eigen::LLT's algorithm on P M P, with its pivot test), then inverted.
Status factor(const Mat5& M, Mat5& T) noexcept {
  Mat5 U;  // upper triangle only
#pragma GCC unroll 5
  for (int k = 4; k >= 0; --k) {
    double x = M(k, k);
#pragma GCC unroll 5
    for (int m = k + 1; m < 5; ++m) x -= U(k, m) * U(k, m);
    if (x <= 0.0) return Status::kNotPositiveDefinite;
    x = std::sqrt(x);
    U(k, k) = x;
    const double r = 1.0 / x;
#pragma GCC unroll 5
    for (int i = k - 1; i >= 0; --i) {
      double y = M(i, k);
#pragma GCC unroll 5
      for (int m = k + 1; m < 5; ++m) y -= U(i, m) * U(k, m);
      U(i, k) = y * r;
    }
  }
  // T' = U^{-1} (upper), by back substitution row by row from the bottom: T(j, i) = (U^{-1})(i, j).
  T.setZero();
#pragma GCC unroll 5
  for (int i = 4; i >= 0; --i) {
    const double d = 1.0 / U(i, i);
    T(i, i) = d;
#pragma GCC unroll 5
    for (int j = i + 1; j < 5; ++j) {
      double y = 0.0;
#pragma GCC unroll 5
      for (int m = i + 1; m <= j; ++m) y += U(i, m) * T(j, m);
      T(j, i) = -y * d;
    }
  }
  return T.allFinite() ? Status::kOk : Status::kNotFinite;
}

// dT and S for a form whose T is already set, from Sd (see PhFormTerms).
//
// d(M^{-1}) = dT T' + T dT' = -M^{-1} dM M^{-1}. With X = T^{-1} dT (lower triangular):
// X + X' = W = -T' dM T, so X is its strict lower part plus half its diagonal, and dT = T X.
// W without dM: with B = A T and R = Sd B (so B' Sd = -R'), -T' dM_i T = -B' (Sd D_i - D_i Sd) B
// = K_i + K_i', K_i = B' D_i R = sum_j A_ji b_j r_j' (b_j, r_j the rows j of B and R). Column i
// of A has A_ji = -1 at j = 0, 1 (i = 0), -1 at j = 3, 4 (i = 1), +1 at j = 0 (i = 2) and +1 at
// j = 4 (i = 3), so with P_j = b_j r_j' + r_j b_j':
//   W_0 = -(P_0 + P_1),  W_1 = -(P_3 + P_4),  W_2 = P_0,  W_3 = P_4.
// (These are the columns of A hard-coded in Model::angles(); the tests check dT against finite
// differences.) Only lower triangles are formed (W and P_j are symmetric; T, X, dT lower).
void complete_form(const Mat5& Sd, const Vec5& p, PhForm& f) noexcept {
  const Mat5& T = f.T;
  const Mat5 B = PhFormTerms::angles(T);
  const Mat5 R = Sd * B;
  std::array<Mat5, 4> X;  // X_i: strict lower triangle of W_i plus half its diagonal; zero above
#pragma GCC unroll 5
  for (int b = 0; b < 5; ++b) {
#pragma GCC unroll 5
    for (int a = 0; a < b; ++a) X[0](a, b) = X[1](a, b) = X[2](a, b) = X[3](a, b) = 0.0;
#pragma GCC unroll 5
    for (int a = b; a < 5; ++a) {
      const double h = a == b ? 0.5 : 1.0;
      const double p0 = B(0, a) * R(0, b) + R(0, a) * B(0, b);
      const double p1 = B(1, a) * R(1, b) + R(1, a) * B(1, b);
      const double p3 = B(3, a) * R(3, b) + R(3, a) * B(3, b);
      const double p4 = B(4, a) * R(4, b) + R(4, a) * B(4, b);
      X[0](a, b) = -h * (p0 + p1);
      X[1](a, b) = -h * (p3 + p4);
      X[2](a, b) = h * p0;
      X[3](a, b) = h * p4;
    }
  }
  Mat5 JT = Mat5::Zero();
  for (int i = 0; i < 4; ++i) {
    Mat5& dT = f.dT[i];  // T X_i, lower triangular
#pragma GCC unroll 5
    for (int b = 0; b < 5; ++b) {
#pragma GCC unroll 5
      for (int a = 0; a < b; ++a) dT(a, b) = 0.0;
#pragma GCC unroll 5
      for (int a = b; a < 5; ++a) {
        double y = 0.0;
#pragma GCC unroll 5
        for (int c = b; c <= a; ++c) y += T(a, c) * X[i](c, b);
        dT(a, b) = y;
      }
    }
    // Column i of J is dT_i' p0 = X_i' p; J T = sum_i J[:, i] T[i, :] (T[i, k] = 0 for k > i).
    Vec5 Jc;
#pragma GCC unroll 5
    for (int b = 0; b < 5; ++b) {
      double y = 0.0;
#pragma GCC unroll 5
      for (int a = b; a < 5; ++a) y += X[i](a, b) * p[a];
      Jc[b] = y;
    }
    for (int k = 0; k <= i; ++k) JT.col(k) += Jc * T(i, k);
  }
  f.S = JT - JT.transpose();
}

}  // namespace

Status cholesky_factor(const Model& model, const Vec5& q, Mat5& T) noexcept {
  return factor(model.mass_matrix(q), T);
}

PhForm ph_form(const Model& model, const Vec5& q, const Vec5& p) noexcept {
  PhForm f;
  Mat5 M, Sd;
  PhFormTerms::evaluate(model, q, M, Sd, f.grad_V);
  f.status = factor(M, f.T);
  if (f.status == Status::kOk) complete_form(Sd, p, f);
  return f;
}

PhForm ph_form_from_velocity(const Model& model, const Vec5& q, const Vec5& dq, Vec5& p) noexcept {
  PhForm f;
  Mat5 M, Sd;
  PhFormTerms::evaluate(model, q, M, Sd, f.grad_V);
  f.status = factor(M, f.T);
  if (f.status != Status::kOk) return f;
  p = f.T.triangularView<Eigen::Lower>().solve(dq);
  complete_form(Sd, p, f);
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
