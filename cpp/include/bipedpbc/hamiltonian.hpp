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
  Mat5 T;                  ///< lower triangular, M^{-1} = T T'
  std::array<Mat5, 4> dT;  ///< dT/dq_i, i = 1..4 (T does not depend on q5)
  Mat5 S;                  ///< skew-symmetric gyroscopic matrix S(q, p)
  Vec5 grad_V;             ///< dV/dq
  Status status = Status::kOk;
};

/// The blocks of T and S the controller uses (paper eq. 15): T_aa = T[0:4, 0:4],
/// T_au = T[4, 0:4]' (the coupling row), t_uu = T[4, 4], S_aa = S[0:4, 0:4], S_au = S[0:4, 4].
struct PhPartition {
  Mat4 T_aa;
  Vec4 T_au;
  double t_uu;
  Mat4 S_aa;
  Vec4 S_au;
};

/// T(q_a), lower triangular with M^{-1} = T T'. kNotPositiveDefinite if M cannot be factored.
Status cholesky_factor(const Model& model, const Vec5& q, Mat5& T) noexcept;

/// T, dT/dq, S(q, p) and grad V at (q, p). S = J T - (J T)' with J = d(T' p0)/dq at fixed
/// p0 = T^{-T} p, the paper's sum over e_i written as matrices.
PhForm ph_form(const Model& model, const Vec5& q, const Vec5& p) noexcept;
/// The same at (q, dq): computes T once and returns the momenta p = T^{-1} dq as well.
PhForm ph_form_from_velocity(const Model& model, const Vec5& q, const Vec5& dq, Vec5& p) noexcept;

PhPartition partition(const PhForm& form) noexcept;

/// p = T^{-1} dq.
Vec5 momenta(const Model& model, const Vec5& q, const Vec5& dq) noexcept;

/// Time derivative of (q, p) under torque u: dq = T p, dp = -T' grad V + S p + T' B u.
Status ph_dynamics(const Model& model, const Vec5& q, const Vec5& p, const Vec4& u, Vec5& dq,
                   Vec5& dp) noexcept;

}  // namespace bipedpbc
