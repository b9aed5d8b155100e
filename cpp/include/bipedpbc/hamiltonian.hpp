#pragma once
// Port-Hamiltonian form of the swing phase (paper §II-D, §III), with the change of momenta
// p = T' M dq = T^{-1} dq, where T(q_a) is LOWER triangular with M^{-1} = T T' (T is the Cholesky
// factor of M^{-1}, not of M). Then H = 1/2 p'p + V(q) and
//   dq = T p,   dp = -T' grad V + S(q, p) p + T' B u,   S skew-symmetric.
// With B = [I4; 0] and T lower triangular, T' B u = [T_aa' u; 0]: the paper's input is
// v = T_aa' u and the torque is u = T_aa^{-T} v.
#include <array>

#include "bipedpbc/model.hpp"

namespace bipedpbc {

/// Everything the pH form gives at one state (q, p).
struct PhForm {
  MatQ T;                          ///< lower triangular, M^{-1} = T T'
  std::array<MatQ, kActuated> dT;  ///< dT/dq_i, i = 1..n-1 (T does not depend on q5)
  MatQ S;                          ///< skew-symmetric gyroscopic matrix S(q, p)
  VecQ grad_V;                     ///< dV/dq
};

/// S = J T_top - (J T_top)' for T_top the first N - 1 rows of T (the skew product that gives the
/// gyroscopic matrix from J = d(T' p0)/dq, which has no column for q_N: T does not depend on it).
template <int N>
MatN<N> skew_product(const Eigen::Matrix<double, N, N - 1>& J, const MatN<N>& T) noexcept {
  MatN<N> JT = MatN<N>::Zero();  // J T = sum_i J[:, i] T[i, :] (T[i, k] = 0 for k > i)
#pragma GCC unroll 8
  for (int i = 0; i < N - 1; ++i)
#pragma GCC unroll 8
    for (int k = 0; k <= i; ++k) JT.col(k) += J.col(i) * T(i, k);
  return JT - JT.transpose();
}

/// The pH form as a control law uses it at (q, dq): T, T^{-1}, grad V, and S and
/// dT/dt = sum_i dT/dq_i dq_i as the factors that apply them to a vector (docs/model.md): a law
/// needs S and dT/dt only times vectors, and neither N x N matrix is formed. L is the number of
/// links whose rows enter (those an actuated joint moves). For N coordinates; PhRate is RABBIT's.
template <int N, int L = N>
struct BasicPhRate {
  using Vec = VecN<N>;
  MatN<N> T;                          ///< lower triangular, M^{-1} = T T'
  MatN<N> T_inv;                      ///< T^{-1} (lower triangular), M = T^{-T} T^{-1}
  Vec grad_V;                         ///< dV/dq
  Eigen::Matrix<double, N, N - 1> J;  ///< S = skew_product(J, T)
  Eigen::Matrix<double, L, N> b, r;   ///< the links' rows of A T and of S_d A T
  Eigen::Matrix<double, L, 1> w;      ///< the links' rates without the unactuated coordinate's

  /// S_aa x, S_aa = S[0:N-1, 0:N-1]: with z = [x; 0], S z = J (T_top z) - T_top' (J' z), and
  /// T_top z = T_aa x, (T_top' y)_a = T_aa' y (T_top's last column is zero).
  VecN<N - 1> S_aa_times(const VecN<N - 1>& x) const noexcept {
    const auto Ja = J.template topRows<N - 1>();
    const auto Taa = T.template topLeftCorner<N - 1, N - 1>();
    const VecN<N - 1> Jx = Ja.transpose() * x;
    return Ja * lower_times(Taa, x) - lower_transpose_times(Taa, Jx);
  }

  /// S_au = S[0:N-1, N-1] = -T_aa' J[N-1, :]' (T_top's last column is zero).
  VecN<N - 1> S_au() const noexcept {
    return -lower_transpose_times(T.template topLeftCorner<N - 1, N - 1>(), VecN<N - 1>(J.row(N - 1).transpose()));
  }

  /// The leading K x K block of dT/dt times x (dT/dt is lower triangular: with K = N - 1 it is
  /// dT_aa/dt x). dT/dt = T X, X = T^{-1} dT/dt the lower half (half its diagonal) of
  /// W = sum_k w_k (b_k r_k' + r_k b_k'): (X x)_a = sum_k w_k (b_k(a) (rho_k(a) + r_k(a) x_a) +
  /// r_k(a) beta_k(a)), rho_k and beta_k the prefix sums of r_k o x and b_k o x before a.
  template <int K = N>
  VecN<K> dT_dt_times(const VecN<K>& x) const noexcept {
    using VecL = Eigen::Matrix<double, L, 1>;
    VecL rho = VecL::Zero(), beta = VecL::Zero();  // the links side by side: rho inclusive of a
    VecN<K> Xx;
#pragma GCC unroll 8
    for (int a = 0; a < K; ++a) {
      rho += r.col(a) * x[a];
      Xx[a] = w.dot(b.col(a).cwiseProduct(rho) + r.col(a).cwiseProduct(beta));
      beta += b.col(a) * x[a];
    }
    return lower_times(T.template topLeftCorner<K, K>(), Xx);
  }

  /// S and dT/dt as matrices, for checks and diagnostics (not the control step).
  MatN<N> S() const noexcept { return skew_product<N>(J, T); }
  MatN<N> dT_dt() const noexcept {
    MatN<N> D;
    for (int c = 0; c < N; ++c) D.col(c) = dT_dt_times<N>(Vec::Unit(c));
    return D;
  }
};
using PhRate = BasicPhRate<kDof, 4>;

/// The blocks of T and S of the paper's eq. 15 (the controller reads them from PhRate's factors;
/// this partition of a PhForm is for analysis): T_aa = T[0:n-1, 0:n-1],
/// T_au = T[n-1, 0:n-1]' (the coupling row), t_uu = T[n-1, n-1], S_aa = S[0:n-1, 0:n-1],
/// S_au = S[0:n-1, n-1].
template <int N>
struct BasicPhPartition {
  MatN<N - 1> T_aa;
  VecN<N - 1> T_au;
  double t_uu;
  MatN<N - 1> S_aa;
  VecN<N - 1> S_au;
};
using PhPartition = BasicPhPartition<kDof>;

template <int N>
BasicPhPartition<N> partition(const MatN<N>& T, const MatN<N>& S) noexcept {
  constexpr int a = N - 1, u = N - 1;
  BasicPhPartition<N> r;
  r.T_aa = T.template topLeftCorner<a, a>();
  r.T_au = T.template block<1, a>(u, 0).transpose();
  r.t_uu = T(u, u);
  r.S_aa = S.template topLeftCorner<a, a>();
  r.S_au = S.template block<a, 1>(0, u);
  return r;
}

/// T(q_a), lower triangular with M^{-1} = T T'. kNotPositiveDefinite if M cannot be factored.
Status cholesky_factor(const Model& model, const VecQ& q, MatQ& T) noexcept;

/// T, dT/dq, S(q, p) and grad V at (q, p). S = J T - (J T)' with J = d(T' p0)/dq at fixed
/// p0 = T^{-T} p, the paper's sum over e_i written as matrices. kNotPositiveDefinite if M cannot
/// be factored.
Status ph_form(const Model& model, const VecQ& q, const VecQ& p, PhForm& form) noexcept;
/// The same at (q, dq): computes T once and returns the momenta p = T^{-1} dq as well.
Status ph_form_from_velocity(const Model& model, const VecQ& q, const VecQ& dq, PhForm& form, VecQ& p) noexcept;
/// The same from terms already evaluated at q (with kMass, kSineWeights and kGravity).
Status ph_form_at(const ModelTerms& terms, const VecQ& dq, PhForm& form, VecQ& p) noexcept;

/// T, T^{-1}, grad V and the factors of S and dT/dt at (q, dq) from terms evaluated there (kMass,
/// kSineWeights, kGravity), and the momenta p = T^{-1} dq.
Status ph_rate_at(const ModelTerms& terms, const VecQ& dq, PhRate& form, VecQ& p) noexcept;

inline PhPartition partition(const PhForm& form) noexcept { return partition<kDof>(form.T, form.S); }

/// p = T^{-1} dq. kNotPositiveDefinite if M cannot be factored.
Status momenta(const Model& model, const VecQ& q, const VecQ& dq, VecQ& p) noexcept;

/// Time derivative of (q, p) under torque u: dq = T p, dp = -T' grad V + S p + T' B u.
Status ph_dynamics(const Model& model, const VecQ& q, const VecQ& p, const VecU& u, VecQ& dq,
                   VecQ& dp) noexcept;

}  // namespace bipedpbc
