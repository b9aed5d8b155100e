#include "bipedpbc/laws.hpp"

#include <Eigen/LU>

namespace bipedpbc {

void constraint_outputs(const VirtualConstraints& c, const VecQ& q, const VecQ& dq, const ModelTerms& m,
                        ControlOutput& out, VecU& hd, VecU& dhd, VecU& ddhd) noexcept {
  c.desired(m.theta, hd, dhd, ddhd);
  out.y = q.head<kActuated>() - hd;
  out.dy = dq.head<kActuated>() - dhd * m.dtheta;
}

Status check_gain(const MatU& K) noexcept {
  if (!K.allFinite()) return Status::kNotFinite;
  if ((K - K.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + K.cwiseAbs().maxCoeff()))
    return Status::kInvalidArgument;
  // Symmetric and every LDL' pivot positive (Sylvester): positive definite. (An eigensolver
  // would say the same and pull Eigen's heap paths into the core.)
  Ldlt<kActuated> f;
  return ldlt(K, f) && f.inv_d.allFinite() ? Status::kOk : Status::kNotPositiveDefinite;
}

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

namespace {
// Solves (K0 - c g') u = r, the rank-one-updated system of the implicit laws, by the
// Sherman-Morrison formula given K0^{-1}: with a = K0^{-1} r and b = K0^{-1} c, g'u solves
// g'u = g'a + (g'b)(g'u). A singular system gives a non-finite u (kNotFinite).
Status solve_rank_one(const MatU& K0_inv, const VecU& c, const VecU& g, const VecU& r,
                      VecU& u) noexcept {
  const VecU a = K0_inv * r;
  const VecU b = K0_inv * c;
  u = a + b * (g.dot(a) / (1.0 - g.dot(b)));
  return u.allFinite() ? Status::kOk : Status::kNotFinite;
}
}  // namespace

// ---- IDA-PBC ----------------------------------------------------------------------------

Status IdaPbc::init(const Model& model, const VirtualConstraints& constraints, const MatU& R1,
                    const MatU& R2) noexcept {
  return init_with_gains(model, constraints, R1, R2, R1_, R2_);
}

Status IdaPbc::compute_at(const ModelTerms& m, const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept {
  if (!ready_) return Status::kNotInitialized;
  constexpr int na = kActuated, iu = kUnactuated;
  PhRate f;
  VecQ p;
  const Status sf = ph_rate_at(m, dq, f, p);
  if (sf != Status::kOk) return sf;
  VecU hd, dhd, ddhd;
  constraint_outputs(constraints_, q, dq, m, out, hd, dhd, ddhd);
  const MatU Taa = f.T.topLeftCorner<na, na>();
  const MatU Taa_inv = lower_inverse(Taa);  // top-left block of T^{-1}
  const PhPartition part = partition(f);

  // Errors (paper §III-B): q~ = q_a - q_d, p~ = p_a - T_aa^{-1} dq_d.
  const VecU dqd = dhd * m.dtheta;
  const VecU pd = Taa_inv * dqd;
  const VecU& q_tilde = out.y;
  out.q_tilde = q_tilde;
  out.p_tilde = p.head<na>() - pd;
  const VecU& p_tilde = out.p_tilde;
  const VecU R1q = R1_ * q_tilde;
  const VecU TinvR1q = Taa_inv * R1q;
  out.w2 = TinvR1q + p_tilde;

  // d/dt T_aa^{-1} = -T_aa^{-1} dT_aa/dt T_aa^{-1} enters only as applied to dq_d - R1 q~, and
  // T_aa^{-1} dq_d = p_d, T_aa^{-1} R1 q~ are at hand: two matrix-vector products, no matrix.
  const MatU dTaa = f.dT_dt.topLeftCorner<na, na>();
  const VecU dTinv_dqd_R1q = -Taa_inv * (dTaa * (pd - TinvR1q));

  // ddtheta = ddtheta0 + g' u, from ddq = M^{-1}(B u - N) with M^{-1} = T T' and N = C dq + G.
  const VecQ Minv_grad = f.T * (f.T.transpose() * m.theta_grad);
  const double ddtheta0 = m.theta_curvature - Minv_grad.dot(m.bias);
  const VecU g = Minv_grad.head<na>();
  // dp_d = d/dt(T_aa^{-1}) dq_d + T_aa^{-1} (h_d'' dtheta^2 + h_d' ddtheta); here without its first
  // term (in dTinv_dqd_R1q).
  const VecU c = Taa_inv * dhd;  // coefficient of ddtheta in dp_d
  const VecU dpd0 = Taa_inv * (ddhd * (m.dtheta * m.dtheta)) + c * ddtheta0;

  // (18): v_c = T_au dV/dq_u - S_au p_u.
  out.v_c = part.T_au * f.grad_V[iu] - part.S_au * p[iu];
  // (21), without its ddtheta part (in c g' u):
  const VecU vt0 = dTinv_dqd_R1q + dpd0 - part.S_aa * pd - Taa.transpose() * (q_tilde - f.grad_V.head<na>()) +
                   (part.S_aa - R2_) * TinvR1q - Taa_inv * (R1_ * (Taa * p_tilde)) - R2_ * p_tilde;
  // T_aa' u = v_c + vt0 + c (g' u)
  const Status s = solve_rank_one(Taa_inv.transpose(), c, g, out.v_c + vt0, out.u);
  if (s != Status::kOk) return s;
  out.v_t = Taa.transpose() * out.u - out.v_c;
  out.lyapunov = 0.5 * (q_tilde.squaredNorm() + out.w2.squaredNorm());
  out.lyapunov_rate = -q_tilde.dot(R1q) - out.w2.dot(R2_ * out.w2);
  return Status::kOk;
}

// ---- [6]: passivity-based HZD --------------------------------------------------------------

Status OutputGainLaw::init(const Model& model, const VirtualConstraints& constraints, const MatU& Kp,
                           const MatU& Kd) noexcept {
  return init_with_gains(model, constraints, Kp, Kd, Kp_, Kd_);
}

Status PassivityHzd::compute_at(const ModelTerms& m, const VecQ& q, const VecQ& dq,
                                ControlOutput& out) const noexcept {
  if (!ready_) return Status::kNotInitialized;
  constexpr int na = kActuated, iu = kUnactuated;
  if (!m.mass_factored) return Status::kNotPositiveDefinite;
  const MatQ& M = m.M;
  const VecQ& N = m.bias;

  // (5): Mbar = M_aa - M_au M_ua / M_uu, Nbar = N_a - M_au N_u / M_uu.
  const VecU Mau = M.block<na, 1>(0, iu);
  const double Muu = M(iu, iu);
  const MatU Mbar = M.topLeftCorner<na, na>() - Mau * Mau.transpose() / Muu;
  const VecU Nbar = N.head<na>() - Mau * (N[iu] / Muu);
  // dMbar/dt from dM/dt.
  const MatQ& dMt = m.dM;
  const VecU dMau = dMt.block<na, 1>(0, iu);
  const double dMuu = dMt(iu, iu);
  const MatU dMbar = dMt.topLeftCorner<na, na>() - (dMau * Mau.transpose() + Mau * dMau.transpose()) / Muu +
                     Mau * Mau.transpose() * (dMuu / (Muu * Muu));
  const MatU L = 0.5 * dMbar;

  VecU hd, dhd, ddhd;
  constraint_outputs(constraints_, q, dq, m, out, hd, dhd, ddhd);
  const VecU &y = out.y, &dy = out.dy;
  const VecQ Minv_grad = m.solve(m.theta_grad);
  const double ddtheta0 = m.theta_curvature - Minv_grad.dot(N);
  const VecU g = Minv_grad.head<na>();
  // hdd_d = h_d'' dtheta^2 + h_d' (ddtheta0 + g' u): u = r + (Mbar h_d') g' u.
  const VecU r = Mbar * (ddhd * (m.dtheta * m.dtheta) + dhd * ddtheta0) - Kp_ * y - (L + Kd_) * dy + Nbar;
  const Status s = solve_rank_one(MatU::Identity(), Mbar * dhd, g, r, out.u);
  if (s != Status::kOk) return s;
  out.lyapunov = 0.5 * dy.dot(Mbar * dy) + 0.5 * y.dot(Kp_ * y);
  out.lyapunov_rate = -dy.dot(Kd_ * dy);
  return Status::kOk;
}

// ---- input-output linearization -------------------------------------------------------------

Status IoLinearization::compute_at(const ModelTerms& m, const VecQ& q, const VecQ& dq,
                                   ControlOutput& out) const noexcept {
  if (!ready_) return Status::kNotInitialized;
  constexpr int na = kActuated;
  if (!m.mass_factored) return Status::kNotPositiveDefinite;
  VecU hd, dhd, ddhd;
  constraint_outputs(constraints_, q, dq, m, out, hd, dhd, ddhd);
  // ddy = H0 ddq - h_d'' dtheta^2 - h_d' curvature, H0 = [I 0] - h_d' grad(theta)'.
  Eigen::Matrix<double, na, kDof> H0 = -dhd * m.theta_grad.transpose();
  H0.leftCols<na>() += MatU::Identity();
  Eigen::Matrix<double, kDof, na> MinvB;  // M^{-1} B
  for (int j = 0; j < na; ++j) MinvB.col(j) = m.solve(VecQ::Unit(j));
  const MatU A = H0 * MinvB;  // decoupling matrix
  const VecU b = -H0 * m.solve(m.bias) - ddhd * (m.dtheta * m.dtheta) - dhd * m.theta_curvature;
  out.u = A.partialPivLu().solve(-Kp_ * out.y - Kd_ * out.dy - b);
  out.lyapunov = out.y.squaredNorm();
  out.lyapunov_rate = 2.0 * out.y.dot(out.dy);
  return out.u.allFinite() ? Status::kOk : Status::kNotFinite;
}

// ---- output PD ---------------------------------------------------------------------------------

Status OutputPd::compute_at(const ModelTerms& m, const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept {
  if (!ready_) return Status::kNotInitialized;
  VecU hd, dhd, ddhd;
  constraint_outputs(constraints_, q, dq, m, out, hd, dhd, ddhd);
  out.u = -Kp_ * out.y - Kd_ * out.dy;
  // V = 1/2 dy' dy + 1/2 y' Kp y: a measure of the error, not a Lyapunov function of this law.
  out.lyapunov = 0.5 * (out.dy.squaredNorm() + out.y.dot(Kp_ * out.y));
  out.lyapunov_rate = 0.0;
  return out.u.allFinite() ? Status::kOk : Status::kNotFinite;
}

}  // namespace control
}  // namespace bipedpbc
