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

/// The pH form as a control law uses it at (q, dq): dT/dt = sum_i dT/dq_i dq_i in place of the
/// n - 1 partials (one triangular product instead of n - 1). For N coordinates; PhRate is RABBIT's.
template <int N>
struct BasicPhRate {
  MatN<N> T;       ///< lower triangular, M^{-1} = T T'
  MatN<N> T_inv;   ///< T^{-1} (lower triangular), M = T^{-T} T^{-1}
  MatN<N> dT_dt;   ///< dT/dt along dq (lower triangular)
  MatN<N> S;       ///< skew-symmetric gyroscopic matrix S(q, p)
  VecN<N> grad_V;  ///< dV/dq
};
using PhRate = BasicPhRate<kDof>;

/// The blocks of T and S the controller uses (paper eq. 15): T_aa = T[0:n-1, 0:n-1],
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

/// T, T^{-1}, dT/dt, S and grad V at (q, dq) from terms evaluated there (kMass, kSineWeights,
/// kGravity), and the momenta p = T^{-1} dq.
Status ph_rate_at(const ModelTerms& terms, const VecQ& dq, PhRate& form, VecQ& p) noexcept;

inline PhPartition partition(const PhForm& form) noexcept { return partition<kDof>(form.T, form.S); }
template <int N>
BasicPhPartition<N> partition(const BasicPhRate<N>& form) noexcept { return partition<N>(form.T, form.S); }

/// p = T^{-1} dq. kNotPositiveDefinite if M cannot be factored.
Status momenta(const Model& model, const VecQ& q, const VecQ& dq, VecQ& p) noexcept;

/// Time derivative of (q, p) under torque u: dq = T p, dp = -T' grad V + S p + T' B u.
Status ph_dynamics(const Model& model, const VecQ& q, const VecQ& p, const VecU& u, VecQ& dq,
                   VecQ& dp) noexcept;

}  // namespace bipedpbc
