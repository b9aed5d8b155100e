#include "bipedpbc/controllers.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <string>

namespace bipedpbc {

void check_gain(const Mat4& K, const char* what) {
  if (!K.allFinite()) throw Error(std::string("gain ") + what + " contains NaN or Inf");
  if ((K - K.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + K.cwiseAbs().maxCoeff()))
    throw Error(std::string("gain ") + what + " must be symmetric");
  const Eigen::SelfAdjointEigenSolver<Mat4> eig(K, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues().minCoeff() > 0.0))
    throw Error(std::string("gain ") + what + " must be positive definite (smallest eigenvalue " +
                std::to_string(eig.eigenvalues().minCoeff()) + ")");
}

Controller::Controller(const Model& model, const Gait& gait) : model_(model), gait_(gait) {
  gait_.validate();
}

// Friend of Model (model.hpp): the model terms of the control laws at (q, dq), all from one
// evaluation of the sines and cosines instead of one per term.
struct ControlTerms {
  enum Need { kPhase = 0, kBias = 1, kMass = 2, kMassRate = 4 };  // kPhase is always included

  ControlTerms(const Model& model, const Gait& gait, const Vec5& q, const Vec5& dq,
               int need) noexcept {
    const Model::Trig t = model.trig(q);
    const Model::ThetaTerms th = model.theta_terms_at(t, dq);
    theta = th.theta;
    grad = th.grad;
    dtheta = grad.dot(dq);
    curvature = th.curvature;
    gait.desired(theta, hd, dhd, ddhd);
    if (need & kBias) N = model.bias_forces_at(t, dq);
    if (need & kMass) {
      M = model.mass_matrix_at(t);
      factored = Model::ldlt(M, ldlt);
    }
    if (need & kMassRate) dM = model.mass_matrix_rate_at(t, dq);
  }
  /// M^{-1} b (with kMass, if factored).
  Vec5 solve(const Vec5& b) const noexcept { return Model::ldlt_solve(ldlt, b); }

  // Always: theta, its rates and the desired outputs (as Controller::Phase).
  double theta, dtheta;
  Vec5 grad;         // d theta / dq
  double curvature;  // dq' Hess(theta) dq
  Vec4 hd, dhd, ddhd;
  Vec5 N;            // kBias: C(q, dq) dq + G(q)
  Mat5 M;            // kMass: M(q), and whether it could be factored
  bool factored = false;
  Model::Ldlt ldlt;
  Mat5 dM;           // kMassRate: dM/dt
};

Controller::Phase Controller::phase(const Vec5& q, const Vec5& dq) const noexcept {
  const ControlTerms m(model_, gait_, q, dq, ControlTerms::kPhase);
  Phase ph;
  ph.theta = m.theta;
  ph.grad = m.grad;
  ph.dtheta = m.dtheta;
  ph.curvature = m.curvature;
  ph.hd = m.hd;
  ph.dhd = m.dhd;
  ph.ddhd = m.ddhd;
  return ph;
}

namespace {
// Inverse of a lower-triangular 4x4 (lower triangular too), by forward substitution.
Mat4 lower_inverse(const Mat4& L) noexcept {
  Mat4 X = Mat4::Zero();
  const Vec4 d = L.diagonal().cwiseInverse();
#pragma GCC unroll 4
  for (int j = 0; j < 4; ++j) {
    X(j, j) = d[j];
#pragma GCC unroll 4
    for (int i = j + 1; i < 4; ++i) {
      double y = 0.0;
#pragma GCC unroll 4
      for (int m = j; m < i; ++m) y += L(i, m) * X(m, j);
      X(i, j) = -y * d[i];
    }
  }
  return X;
}

// Solves (K0 - c g') u = r, the rank-one-updated system of the implicit laws, by the
// Sherman-Morrison formula given K0^{-1}: with a = K0^{-1} r and b = K0^{-1} c, g'u solves
// g'u = g'a + (g'b)(g'u). A singular system gives a non-finite u (kNotFinite).
Status solve_rank_one(const Mat4& K0_inv, const Vec4& c, const Vec4& g, const Vec4& r,
                      Vec4& u) noexcept {
  const Vec4 a = K0_inv * r;
  const Vec4 b = K0_inv * c;
  u = a + b * (g.dot(a) / (1.0 - g.dot(b)));
  return u.allFinite() ? Status::kOk : Status::kNotFinite;
}
}  // namespace

// ---- IDA-PBC ----------------------------------------------------------------------------

IdaPbc::IdaPbc(const Model& model, const Gait& gait, const Mat4& R1, const Mat4& R2)
    : Controller(model, gait), R1_(R1), R2_(R2) {
  check_gain(R1, "R1");
  check_gain(R2, "R2");
}

Status IdaPbc::compute(const Vec5& q, const Vec5& dq, Vec4& u) noexcept {
  if (!q.allFinite() || !dq.allFinite()) return Status::kNotFinite;
  Vec5 p;
  const PhForm f = ph_form_from_velocity(model_, q, dq, p);
  if (f.status != Status::kOk) return f.status;
  const ControlTerms ph(model_, gait_, q, dq, ControlTerms::kBias);
  const Mat4 Taa = f.T.topLeftCorner<4, 4>();
  const Mat4 Taa_inv = lower_inverse(Taa);  // top-left block of T^{-1}
  const PhPartition part = partition(f);

  // Errors (paper §III-B): q~ = q_a - q_d, p~ = p_a - T_aa^{-1} dq_d.
  const Vec4 dqd = ph.dhd * ph.dtheta;
  const Vec4 pd = Taa_inv * dqd;
  q_tilde_ = q.head<4>() - ph.hd;
  p_tilde_ = p.head<4>() - pd;
  const Vec4 R1q = R1_ * q_tilde_;
  const Vec4 TinvR1q = Taa_inv * R1q;
  w2_ = TinvR1q + p_tilde_;

  // d/dt T_aa^{-1} = -T_aa^{-1} dT_aa/dt T_aa^{-1}, with dT/dt = sum_i dT/dq_i dq_i.
  Mat4 dTaa = Mat4::Zero();
  for (int i = 0; i < 4; ++i) dTaa.noalias() += f.dT[i].topLeftCorner<4, 4>() * dq[i];
  const Mat4 dTaa_inv = -Taa_inv * dTaa * Taa_inv;

  // ddtheta = ddtheta0 + g' u, from ddq = M^{-1}(B u - N) with M^{-1} = T T' and N = C dq + G.
  const Vec5 Minv_grad = f.T * (f.T.transpose() * ph.grad);
  const double ddtheta0 = ph.curvature - Minv_grad.dot(ph.N);
  const Vec4 g = Minv_grad.head<4>();
  // dp_d = d/dt(T_aa^{-1}) dq_d + T_aa^{-1} (h_d'' dtheta^2 + h_d' ddtheta).
  const Vec4 c = Taa_inv * ph.dhd;  // coefficient of ddtheta in dp_d
  const Vec4 dpd0 = dTaa_inv * dqd + Taa_inv * (ph.ddhd * (ph.dtheta * ph.dtheta)) + c * ddtheta0;

  // (18): v_c = T_au dV/dq_u - S_au p_u.
  v_c_ = part.T_au * f.grad_V[4] - part.S_au * p[4];
  // (21), without its ddtheta part (in c g' u):
  const Vec4 vt0 = -dTaa_inv * R1q + dpd0 - part.S_aa * pd - Taa.transpose() * (q_tilde_ - f.grad_V.head<4>()) +
                   (part.S_aa - R2_) * TinvR1q - Taa_inv * (R1_ * (Taa * p_tilde_)) - R2_ * p_tilde_;
  // T_aa' u = v_c + vt0 + c (g' u)
  const Status s = solve_rank_one(Taa_inv.transpose(), c, g, v_c_ + vt0, u);
  if (s != Status::kOk) return s;
  v_t_ = Taa.transpose() * u - v_c_;
  y_ = q_tilde_;
  dy_ = dq.head<4>() - dqd;
  lyapunov_ = 0.5 * (q_tilde_.squaredNorm() + w2_.squaredNorm());
  lyapunov_rate_ = -q_tilde_.dot(R1q) - w2_.dot(R2_ * w2_);
  return Status::kOk;
}

// ---- [6]: passivity-based HZD --------------------------------------------------------------

PassivityHzd::PassivityHzd(const Model& model, const Gait& gait, const Mat4& Kp, const Mat4& Kd)
    : Controller(model, gait), Kp_(Kp), Kd_(Kd) {
  check_gain(Kp, "Kp");
  check_gain(Kd, "Kd");
}

Status PassivityHzd::compute(const Vec5& q, const Vec5& dq, Vec4& u) noexcept {
  if (!q.allFinite() || !dq.allFinite()) return Status::kNotFinite;
  const ControlTerms ph(model_, gait_, q, dq,
                        ControlTerms::kBias | ControlTerms::kMass | ControlTerms::kMassRate);
  if (!ph.factored) return Status::kNotPositiveDefinite;
  const Mat5& M = ph.M;
  const Vec5& N = ph.N;

  // (5): Mbar = M_aa - M_au M_ua / M_uu, Nbar = N_a - M_au N_u / M_uu.
  const Vec4 Mau = M.block<4, 1>(0, 4);
  const double Muu = M(4, 4);
  const Mat4 Mbar = M.topLeftCorner<4, 4>() - Mau * Mau.transpose() / Muu;
  const Vec4 Nbar = N.head<4>() - Mau * (N[4] / Muu);
  // dMbar/dt from dM/dt.
  const Mat5& dMt = ph.dM;
  const Vec4 dMau = dMt.block<4, 1>(0, 4);
  const double dMuu = dMt(4, 4);
  const Mat4 dMbar = dMt.topLeftCorner<4, 4>() - (dMau * Mau.transpose() + Mau * dMau.transpose()) / Muu +
                     Mau * Mau.transpose() * (dMuu / (Muu * Muu));
  const Mat4 L = 0.5 * dMbar;

  y_ = q.head<4>() - ph.hd;
  dy_ = dq.head<4>() - ph.dhd * ph.dtheta;
  const Vec5 Minv_grad = ph.solve(ph.grad);
  const double ddtheta0 = ph.curvature - Minv_grad.dot(N);
  const Vec4 g = Minv_grad.head<4>();
  // hdd_d = h_d'' dtheta^2 + h_d' (ddtheta0 + g' u): u = r + (Mbar h_d') g' u.
  const Vec4 r = Mbar * (ph.ddhd * (ph.dtheta * ph.dtheta) + ph.dhd * ddtheta0) - Kp_ * y_ - (L + Kd_) * dy_ + Nbar;
  const Status s = solve_rank_one(Mat4::Identity(), Mbar * ph.dhd, g, r, u);
  if (s != Status::kOk) return s;
  lyapunov_ = 0.5 * dy_.dot(Mbar * dy_) + 0.5 * y_.dot(Kp_ * y_);
  lyapunov_rate_ = -dy_.dot(Kd_ * dy_);
  return Status::kOk;
}

// ---- input-output linearization -------------------------------------------------------------

IoLinearization::IoLinearization(const Model& model, const Gait& gait, const Mat4& Kp, const Mat4& Kd)
    : Controller(model, gait), Kp_(Kp), Kd_(Kd) {
  check_gain(Kp, "Kp");
  check_gain(Kd, "Kd");
}

Status IoLinearization::compute(const Vec5& q, const Vec5& dq, Vec4& u) noexcept {
  if (!q.allFinite() || !dq.allFinite()) return Status::kNotFinite;
  const ControlTerms ph(model_, gait_, q, dq, ControlTerms::kBias | ControlTerms::kMass);
  if (!ph.factored) return Status::kNotPositiveDefinite;
  // ddy = H0 ddq - h_d'' dtheta^2 - h_d' curvature, H0 = [I4 0] - h_d' grad(theta)'.
  Eigen::Matrix<double, 4, 5> H0 = -ph.dhd * ph.grad.transpose();
  H0.leftCols<4>() += Mat4::Identity();
  Eigen::Matrix<double, 5, 4> MinvB;  // M^{-1} B
  for (int j = 0; j < 4; ++j) MinvB.col(j) = ph.solve(Vec5::Unit(j));
  const Mat4 A = H0 * MinvB;  // decoupling matrix
  const Vec4 b = -H0 * ph.solve(ph.N) - ph.ddhd * (ph.dtheta * ph.dtheta) - ph.dhd * ph.curvature;
  y_ = q.head<4>() - ph.hd;
  dy_ = dq.head<4>() - ph.dhd * ph.dtheta;
  u = A.partialPivLu().solve(-Kp_ * y_ - Kd_ * dy_ - b);
  lyapunov_ = y_.squaredNorm();
  lyapunov_rate_ = 2.0 * y_.dot(dy_);
  return u.allFinite() ? Status::kOk : Status::kNotFinite;
}

}  // namespace bipedpbc
