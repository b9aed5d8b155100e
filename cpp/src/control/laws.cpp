#include "bipedpbc/laws.hpp"

#include <Eigen/LU>

namespace bipedpbc {

template <int R>
Status check_gain(const MatN<R>& K) noexcept {
  if (!K.allFinite()) return Status::kNotFinite;
  if ((K - K.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + K.cwiseAbs().maxCoeff()))
    return Status::kInvalidArgument;
  // Symmetric and every LDL' pivot positive (Sylvester): positive definite. (An eigensolver
  // would say the same and pull Eigen's heap paths into the core.)
  Ldlt<R> f;
  return ldlt(K, f) && f.inv_d.allFinite() ? Status::kOk : Status::kNotPositiveDefinite;
}

namespace {
// The solution of (K0 - c g') u = r, the rank-one-updated system of the implicit laws, by the
// Sherman-Morrison formula from a = K0^{-1} r and b = K0^{-1} c: g'u solves g'u = g'a + (g'b)(g'u).
// A singular system gives a non-finite u (kNotFinite).
template <int R>
Status rank_one_solution(const VecN<R>& a, const VecN<R>& b, const VecN<R>& g, VecN<R>& u) noexcept {
  u = a + b * (g.dot(a) / (1.0 - g.dot(b)));
  return u.allFinite() ? Status::kOk : Status::kNotFinite;
}

// The unactuated row of M ddq + N = B u eliminated (paper eq. 5), as [6] and IO-linearization use
// it: ddq_u = -(M_ua ddq_a + N_u) / M_uu, so Mbar ddq_a + Nbar = u with Mbar = M_aa - M_au M_ua / M_uu
// and Nbar = N_a - M_au N_u / M_uu, and ddtheta = gamma' ddq_a + d0 with
// gamma = grad_a - M_au grad_u / M_uu and d0 = curvature - grad_u N_u / M_uu.
template <int N>
struct UnactuatedReduction {
  VecN<N - 1> Mau_over_Muu;
  double Muu;
  MatN<N - 1> Mbar;
  VecN<N - 1> Nbar, gamma;
  double d0;
};

template <int N>
UnactuatedReduction<N> unactuated_reduction(const BasicModelTerms<N>& m) noexcept {
  constexpr int na = N - 1, iu = N - 1;
  UnactuatedReduction<N> r;
  const VecN<N - 1> Mau = m.M.template block<na, 1>(0, iu);
  r.Muu = m.M(iu, iu);
  const double inv_Muu = 1.0 / r.Muu;
  const double grad_u = m.theta_grad[iu];
  r.Mau_over_Muu = Mau * inv_Muu;
  // The outer product first, then the scalar: Mbar symmetric bit for bit (ldlt reads one triangle).
  r.Mbar = m.M.template topLeftCorner<na, na>() - (Mau * Mau.transpose()) * inv_Muu;
  r.Nbar = m.bias.template head<na>() - r.Mau_over_Muu * m.bias[iu];
  r.gamma = m.theta_grad.template head<na>() - r.Mau_over_Muu * grad_u;
  r.d0 = m.theta_curvature - grad_u * m.bias[iu] * inv_Muu;
  return r;
}
}  // namespace

// ---- IDA-PBC ----------------------------------------------------------------------------

template <int N, int L>
Status ida_pbc_law(const BasicOutputPolynomial<N>& h_, const MatN<N - 1>& R1_, const MatN<N - 1>& R2_,
                   const BasicModelTerms<N>& m, const BasicPhRate<N, L>& f, const VecN<N>& p, const VecN<N>& q,
                   const VecN<N>& dq, BasicControlOutput<N>& out) noexcept {
  using VecA = VecN<N - 1>;
  constexpr int na = N - 1, iu = N - 1;
  VecA hd, dhd, ddhd;
  constraint_outputs<N>(h_, q, dq, m, out, hd, dhd, ddhd);
  // T is lower triangular, so T_aa^{-1} = (T^{-1})_aa: Li below. Every product with T_aa and Li
  // is triangular; S and dT/dt are applied to vectors from their factors (BasicPhRate).
  const auto Taa = f.T.template topLeftCorner<na, na>();
  const auto Li = f.T_inv.template topLeftCorner<na, na>();

  // Errors (paper §III-B): q~ = q_a - q_d, p~ = p_a - T_aa^{-1} dq_d, with dq_d = h_d' dtheta and
  // c = T_aa^{-1} h_d' (which dp_d needs as well): p_d = c dtheta.
  const VecA c = lower_times(Li, dhd);
  const VecA pd = c * m.dtheta;
  const VecA& q_tilde = out.y;
  out.q_tilde = q_tilde;
  out.p_tilde = p.template head<na>() - pd;
  const VecA& p_tilde = out.p_tilde;
  const VecA R1q = R1_ * q_tilde;
  const VecA TinvR1q = lower_times(Li, R1q);
  out.w2 = TinvR1q + p_tilde;
  const VecA R2w2 = R2_ * out.w2;
  const VecA e = pd - TinvR1q;  // T_aa^{-1} (dq_d - R1 q~)

  // ddtheta = ddtheta0 + g' u, from ddq = M^{-1}(B u - N) with M^{-1} = T T' and N = C dq + G.
  const VecN<N> Minv_grad = lower_times(f.T, lower_transpose_times(f.T, m.theta_grad));
  const double ddtheta0 = m.theta_curvature - Minv_grad.dot(m.bias);
  const VecA g = Minv_grad.template head<na>();

  // (18): v_c = T_au dV/dq_u - S_au p_u.
  const VecA T_au = f.T.template block<1, na>(iu, 0).transpose();
  out.v_c = T_au * f.grad_V[iu] - f.S_au() * p[iu];
  // (21), without its ddtheta part (in c g' u). Its terms with T_aa^{-1} in front share one product:
  //   d/dt(T_aa^{-1}) (dq_d - R1 q~) = -T_aa^{-1} dT_aa/dt e (d/dt T_aa^{-1} = -T_aa^{-1} dT_aa/dt T_aa^{-1}),
  //   dp_d without its first term = T_aa^{-1} (h_d'' dtheta^2 + h_d' ddtheta0), and -T_aa^{-1} R1 T_aa p~
  //   with T_aa p~ = dq_a - dq_d = dy (T_aa p_a = (T p)_a = dq_a, T lower triangular);
  // and -S_aa p_d + S_aa T_aa^{-1} R1 q~ = -S_aa e, -R2 (T_aa^{-1} R1 q~ + p~) = -R2 w2.
  const VecA under_Li = -f.template dT_dt_times<na>(e) + ddhd * (m.dtheta * m.dtheta) + dhd * ddtheta0 - R1_ * out.dy;
  const VecA vt0 = lower_times(Li, under_Li) - f.S_aa_times(e) -
                   lower_transpose_times(Taa, VecA(q_tilde - f.grad_V.template head<na>())) - R2w2;
  // T_aa' u = v_c + vt0 + c (g' u): u = T_aa^{-T} (v_c + vt0) + T_aa^{-T} c (g' u), and T_aa^{-T} = Li'.
  const Status s = rank_one_solution<na>(lower_transpose_times(Li, VecA(out.v_c + vt0)), lower_transpose_times(Li, c),
                                         g, out.u);
  if (s != Status::kOk) return s;
  out.v_t = lower_transpose_times(Taa, out.u) - out.v_c;
  out.lyapunov = 0.5 * (q_tilde.squaredNorm() + out.w2.squaredNorm());
  out.lyapunov_rate = -q_tilde.dot(R1q) - out.w2.dot(R2w2);
  return Status::kOk;
}

// ---- [6]: passivity-based HZD --------------------------------------------------------------

template <int N>
Status passivity_hzd_law(const BasicOutputPolynomial<N>& h_, const MatN<N - 1>& Kp_, const MatN<N - 1>& Kd_,
                         const BasicModelTerms<N>& m, const VecN<N>& q, const VecN<N>& dq,
                         BasicControlOutput<N>& out) noexcept {
  using VecA = VecN<N - 1>;
  using MatA = MatN<N - 1>;
  constexpr int na = N - 1, iu = N - 1;
  // (5): Mbar, Nbar, and theta's acceleration from the unactuated row.
  const UnactuatedReduction<N> red = unactuated_reduction<N>(m);
  const double Muu = red.Muu;
  const MatA& Mbar = red.Mbar;
  const VecA& Nbar = red.Nbar;
  VecA hd, dhd, ddhd;
  constraint_outputs<N>(h_, q, dq, m, out, hd, dhd, ddhd);
  const VecA &y = out.y, &dy = out.dy;
  // The paper's L = dMbar/dt / 2 is applied to dy without forming dMbar: with s = M_au / M_uu,
  // Mbar = M_aa - s M_ua, so dMbar = dM_aa - (dM_au s' + s dM_ua) + s s' dM_uu.
  const MatN<N>& dM = m.dM;
  const VecA dMau = dM.template block<na, 1>(0, iu);
  const VecA& s_au = red.Mau_over_Muu;
  const double s_dy = s_au.dot(dy);
  const VecA dMbar_dy =
      dM.template topLeftCorner<na, na>() * dy - dMau * s_dy - s_au * (dMau.dot(dy) - dM(iu, iu) * s_dy);
  // ddtheta = ddtheta0 + g' u without factoring M: ddtheta = gamma' ddq_a + d0 and
  // ddq_a = Mbar^{-1} (u - Nbar), so g = Mbar^{-1} gamma (the Schur complement's 4 x 4 solve)
  // and ddtheta0 = d0 - g' Nbar.
  Ldlt<na> Mbar_factor;  // M is positive definite iff M_uu > 0 and Mbar is
  if (!(Muu > 0.0) || !ldlt(Mbar, Mbar_factor)) return Status::kNotPositiveDefinite;
  const VecA g = ldlt_solve(Mbar_factor, red.gamma);
  const double ddtheta0 = red.d0 - g.dot(Nbar);
  // hdd_d = h_d'' dtheta^2 + h_d' (ddtheta0 + g' u): u = r + (Mbar h_d') g' u.
  const VecA Mbar_dhd = Mbar * dhd, Kp_y = Kp_ * y, Kd_dy = Kd_ * dy;
  const VecA r = (Mbar * ddhd) * (m.dtheta * m.dtheta) + Mbar_dhd * ddtheta0 - Kp_y - 0.5 * dMbar_dy - Kd_dy + Nbar;
  const Status s = rank_one_solution<na>(r, Mbar_dhd, g, out.u);
  if (s != Status::kOk) return s;
  out.lyapunov = 0.5 * dy.dot(Mbar * dy) + 0.5 * y.dot(Kp_y);
  out.lyapunov_rate = -dy.dot(Kd_dy);
  return Status::kOk;
}

// ---- input-output linearization -------------------------------------------------------------

template <int N>
Status io_linearization_law(const BasicOutputPolynomial<N>& h_, const MatN<N - 1>& Kp_, const MatN<N - 1>& Kd_,
                            const BasicModelTerms<N>& m, const VecN<N>& q, const VecN<N>& dq,
                            BasicControlOutput<N>& out) noexcept {
  using VecA = VecN<N - 1>;
  VecA hd, dhd, ddhd;
  constraint_outputs<N>(h_, q, dq, m, out, hd, dhd, ddhd);
  // With the unactuated row eliminated (ddtheta = gamma' ddq_a + d0, Mbar ddq_a + Nbar = u),
  // ddy = ddq_a - h_d'' dtheta^2 - h_d' ddtheta = v asks (I - h_d' gamma') ddq_a = w, solved by
  // Sherman-Morrison, and u = Mbar ddq_a + Nbar: no factorization of M and no decoupling matrix.
  const UnactuatedReduction<N> red = unactuated_reduction<N>(m);
  const VecA w = -Kp_ * out.y - Kd_ * out.dy + ddhd * (m.dtheta * m.dtheta) + dhd * red.d0;
  const VecA ddqa = w + dhd * (red.gamma.dot(w) / (1.0 - red.gamma.dot(dhd)));  // singular decoupling: not finite
  out.u = red.Mbar * ddqa + red.Nbar;
  out.lyapunov = out.y.squaredNorm();
  out.lyapunov_rate = 2.0 * out.y.dot(out.dy);
  return out.u.allFinite() ? Status::kOk : Status::kNotFinite;
}

// ---- output PD ---------------------------------------------------------------------------------

template <int N>
Status output_pd_law(const BasicOutputPolynomial<N>& h_, const MatN<N - 1>& Kp_, const MatN<N - 1>& Kd_,
                     const BasicModelTerms<N>& m, const VecN<N>& q, const VecN<N>& dq,
                     BasicControlOutput<N>& out) noexcept {
  VecN<N - 1> hd, dhd, ddhd;
  constraint_outputs<N>(h_, q, dq, m, out, hd, dhd, ddhd);
  out.u = -Kp_ * out.y - Kd_ * out.dy;
  // V = 1/2 dy' dy + 1/2 y' Kp y: a measure of the error, not a Lyapunov function of this law.
  out.lyapunov = 0.5 * (out.dy.squaredNorm() + out.y.dot(Kp_ * out.y));
  out.lyapunov_rate = 0.0;
  return out.u.allFinite() ? Status::kOk : Status::kNotFinite;
}

#define BIPEDPBC_LAWS(N)                                                                                          \
  template Status check_gain<N - 1>(const MatN<N - 1>&) noexcept;                                                  \
  template Status ida_pbc_law<N, N>(const BasicOutputPolynomial<N>&, const MatN<N - 1>&, const MatN<N - 1>&,    \
                                    const BasicModelTerms<N>&, const BasicPhRate<N>&, const VecN<N>&,             \
                                    const VecN<N>&, const VecN<N>&, BasicControlOutput<N>&) noexcept;             \
  template Status passivity_hzd_law<N>(const BasicOutputPolynomial<N>&, const MatN<N - 1>&, const MatN<N - 1>&, \
                                       const BasicModelTerms<N>&, const VecN<N>&, const VecN<N>&,                  \
                                       BasicControlOutput<N>&) noexcept;                                           \
  template Status io_linearization_law<N>(const BasicOutputPolynomial<N>&, const MatN<N - 1>&,                  \
                                          const MatN<N - 1>&, const BasicModelTerms<N>&, const VecN<N>&,           \
                                          const VecN<N>&, BasicControlOutput<N>&) noexcept;                        \
  template Status output_pd_law<N>(const BasicOutputPolynomial<N>&, const MatN<N - 1>&, const MatN<N - 1>&,     \
                                   const BasicModelTerms<N>&, const VecN<N>&, const VecN<N>&,                      \
                                   BasicControlOutput<N>&) noexcept;
BIPEDPBC_LAWS(3)
BIPEDPBC_LAWS(5)
BIPEDPBC_LAWS(7)
#undef BIPEDPBC_LAWS

namespace control {

Status Law::compute(const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept {
  if (!ready_) return Status::kNotInitialized;
  if (!q.allFinite() || !dq.allFinite()) return Status::kNotFinite;
  return compute_at(model_.terms(q, dq, terms_needed()), q, dq, out);
}

Status Law::init(const Model& model, const VirtualConstraints& constraints) noexcept {
  if (constraints.check() != ConstraintProblem::kNone) return Status::kInvalidArgument;
  model_ = model;
  constraints_ = constraints;
  outputs_ = OutputPolynomial(constraints);
  return Status::kOk;
}

Status Law::init_with_gains(const Model& model, const VirtualConstraints& constraints, const MatU& gain1,
                            const MatU& gain2, MatU& own1, MatU& own2) noexcept {
  ready_ = false;
  for (const MatU* K : {&gain1, &gain2})
    if (const Status s = check_gain(*K); s != Status::kOk) return s;
  if (const Status s = init(model, constraints); s != Status::kOk) return s;
  own1 = gain1;
  own2 = gain2;
  ready_ = true;
  return Status::kOk;
}

// ---- IDA-PBC ----------------------------------------------------------------------------

Status IdaPbc::init(const Model& model, const VirtualConstraints& constraints, const MatU& R1,
                    const MatU& R2) noexcept {
  return init_with_gains(model, constraints, R1, R2, R1_, R2_);
}

Status IdaPbc::compute_at(const ModelTerms& m, const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept {
  if (!ready_) return Status::kNotInitialized;
  PhRate f;
  VecQ p;
  const Status sf = ph_rate_at(m, dq, f, p);
  if (sf != Status::kOk) return sf;
  return ida_pbc_law<kDof>(outputs_, R1_, R2_, m, f, p, q, dq, out);
}

// ---- [6]: passivity-based HZD --------------------------------------------------------------

Status OutputGainLaw::init(const Model& model, const VirtualConstraints& constraints, const MatU& Kp,
                           const MatU& Kd) noexcept {
  return init_with_gains(model, constraints, Kp, Kd, Kp_, Kd_);
}

Status PassivityHzd::compute_at(const ModelTerms& m, const VecQ& q, const VecQ& dq,
                                ControlOutput& out) const noexcept {
  if (!ready_) return Status::kNotInitialized;
  return passivity_hzd_law<kDof>(outputs_, Kp_, Kd_, m, q, dq, out);
}

// ---- input-output linearization -------------------------------------------------------------

Status IoLinearization::compute_at(const ModelTerms& m, const VecQ& q, const VecQ& dq,
                                   ControlOutput& out) const noexcept {
  if (!ready_) return Status::kNotInitialized;
  return io_linearization_law<kDof>(outputs_, Kp_, Kd_, m, q, dq, out);
}

// ---- output PD ---------------------------------------------------------------------------------

Status OutputPd::compute_at(const ModelTerms& m, const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept {
  if (!ready_) return Status::kNotInitialized;
  return output_pd_law<kDof>(outputs_, Kp_, Kd_, m, q, dq, out);
}

}  // namespace control
}  // namespace bipedpbc
