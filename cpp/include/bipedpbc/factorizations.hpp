#pragma once
// Hand-written factorizations of small fixed-size matrices, for the hot paths: Eigen's general
// routines cost several times more at these sizes. Fully unrolled by `#pragma GCC unroll`
// (honoured by GCC and Clang). Each is checked against Eigen in tests/cpp/test_model.cpp.
#include <cmath>

#include <Eigen/Core>

#include "bipedpbc/status.hpp"

namespace bipedpbc {

/// M = L D L' for an N x N symmetric positive definite M (the square-root-free Cholesky
/// factorization): L unit lower triangular (its strict lower triangle is stored), D = diag(1 / inv_d).
template <int N>
struct Ldlt {
  using Vec = Eigen::Matrix<double, N, 1>;
  Eigen::Matrix<double, N, N> L;
  Eigen::Matrix<double, N, 1> inv_d;
};

/// Factors M (only its lower triangle is read). false if a pivot d_k is <= 0: the test of
/// Eigen::LLT, whose pivots before the square root are the same d_k. A NaN pivot passes the test
/// and propagates into a non-finite solution.
template <int N>
bool ldlt(const Eigen::Matrix<double, N, N>& M, Ldlt<N>& f) noexcept {
  // Column by column, as Eigen::LLT's unblocked algorithm but without square roots (their
  // latency is on the critical path).
  auto& L = f.L;
  Eigen::Matrix<double, N, 1> d;
#pragma GCC unroll 8
  for (int k = 0; k < N; ++k) {
    Eigen::Matrix<double, N, 1> w;  // w_m = L_km d_m
    double x = M(k, k);
#pragma GCC unroll 8
    for (int m = 0; m < k; ++m) {
      w[m] = L(k, m) * d[m];
      x -= L(k, m) * w[m];
    }
    if (x <= 0.0) return false;
    d[k] = x;
    const double r = f.inv_d[k] = 1.0 / x;
#pragma GCC unroll 8
    for (int i = k + 1; i < N; ++i) {
      double y = M(i, k);
#pragma GCC unroll 8
      for (int m = 0; m < k; ++m) y -= L(i, m) * w[m];
      L(i, k) = y * r;
    }
  }
  return true;
}

/// x with M x = b, M = L D L' factored by ldlt().
template <int N>
typename Ldlt<N>::Vec ldlt_solve(const Ldlt<N>& f, const typename Ldlt<N>::Vec& b) noexcept {
  const auto& L = f.L;
  Eigen::Matrix<double, N, 1> x;
#pragma GCC unroll 8
  for (int i = 0; i < N; ++i) {  // L y = b (unit diagonal)
    double y = b[i];
#pragma GCC unroll 8
    for (int m = 0; m < i; ++m) y -= L(i, m) * x[m];
    x[i] = y;
  }
  x = x.cwiseProduct(f.inv_d);  // D z = y
#pragma GCC unroll 8
  for (int i = N - 2; i >= 0; --i) {  // L' x = z
    double y = x[i];
#pragma GCC unroll 8
    for (int m = i + 1; m < N; ++m) y -= L(m, i) * x[m];
    x[i] = y;
  }
  return x;
}

/// T lower triangular with M^{-1} = T T', for an N x N SPD M (only its upper triangle is read).
/// With P the index reversal, P M P = L L' (ordinary Cholesky), so M = U U' with U = P L P upper
/// triangular, and M^{-1} = U^{-T} U^{-1}: T = U^{-T}. U is computed directly (Eigen::LLT's
/// algorithm on P M P, with its pivot test), then inverted. With T_inv, T^{-1} = U' as well (free:
/// it is the factor, built in *T_inv); T_inv must not be &T. Both strict upper triangles are zero.
/// On kNotPositiveDefinite, T is untouched and *T_inv holds part of the factor.
template <int N>
Status inverse_cholesky_factor(const Eigen::Matrix<double, N, N>& M, Eigen::Matrix<double, N, N>& T,
                               Eigen::Matrix<double, N, N>* T_inv = nullptr) noexcept {
  Eigen::Matrix<double, N, N> own;
  Eigen::Matrix<double, N, N>& L = T_inv ? *T_inv : own;  // L = U', lower: U(i, k) is L(k, i)
#pragma GCC unroll 8
  for (int k = N - 1; k >= 0; --k) {
    double x = M(k, k);
#pragma GCC unroll 8
    for (int m = k + 1; m < N; ++m) x -= L(m, k) * L(m, k);
    if (x <= 0.0) return Status::kNotPositiveDefinite;
    x = std::sqrt(x);
    L(k, k) = x;
    const double r = 1.0 / x;
#pragma GCC unroll 8
    for (int i = k - 1; i >= 0; --i) {
      double y = M(i, k);
#pragma GCC unroll 8
      for (int m = k + 1; m < N; ++m) y -= L(m, i) * L(m, k);
      L(k, i) = y * r;
    }
  }
  // T' = U^{-1} (upper), by back substitution row by row from the bottom: T(j, i) = (U^{-1})(i, j).
#pragma GCC unroll 8
  for (int i = N - 1; i >= 0; --i) {
    const double d = 1.0 / L(i, i);
    T(i, i) = d;
#pragma GCC unroll 8
    for (int j = i + 1; j < N; ++j) {
      double y = 0.0;
#pragma GCC unroll 8
      for (int m = i + 1; m <= j; ++m) y += L(m, i) * T(j, m);
      T(j, i) = -y * d;
    }
  }
#pragma GCC unroll 8
  for (int c = 1; c < N; ++c)
#pragma GCC unroll 8
    for (int r = 0; r < c; ++r) T(r, c) = L(r, c) = 0.0;
  return T.allFinite() ? Status::kOk : Status::kNotFinite;
}

/// L x for an N x N lower-triangular L (its strict upper triangle is not read), a matrix or a
/// fixed-size block of one: Eigen's triangular product goes through a general out-of-line kernel,
/// several times dearer at this size.
template <class Lower, int N = Lower::RowsAtCompileTime>
Eigen::Matrix<double, N, 1> lower_times(const Eigen::MatrixBase<Lower>& L, const Eigen::Matrix<double, N, 1>& x) noexcept {
  static_assert(N > 0 && Lower::RowsAtCompileTime == N && Lower::ColsAtCompileTime == N,
                "lower_times needs a fixed-size square matrix");
  Eigen::Matrix<double, N, 1> y;
#pragma GCC unroll 8
  for (int r = 0; r < N; ++r) {
    double v = 0.0;
#pragma GCC unroll 8
    for (int c = 0; c <= r; ++c) v += L(r, c) * x[c];
    y[r] = v;
  }
  return y;
}

/// L' x for an N x N lower-triangular L (its strict upper triangle is not read), a matrix or a
/// fixed-size block of one.
template <class Lower, int N = Lower::RowsAtCompileTime>
Eigen::Matrix<double, N, 1> lower_transpose_times(const Eigen::MatrixBase<Lower>& L,
                                                  const Eigen::Matrix<double, N, 1>& x) noexcept {
  static_assert(N > 0 && Lower::RowsAtCompileTime == N && Lower::ColsAtCompileTime == N,
                "lower_transpose_times needs a fixed-size square matrix");
  Eigen::Matrix<double, N, 1> y;
#pragma GCC unroll 8
  for (int c = 0; c < N; ++c) {
    double v = 0.0;
#pragma GCC unroll 8
    for (int r = c; r < N; ++r) v += L(r, c) * x[r];
    y[c] = v;
  }
  return y;
}

}  // namespace bipedpbc
