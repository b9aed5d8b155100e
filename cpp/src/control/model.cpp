// Five-link biped dynamics in absolute link angles phi = A q. Each CoM is a sum of link
// vectors, c_i = sum_k a_ik (sin phi_k, cos phi_k), so the kinetic energy is
// 1/2 dphi' M_phi dphi with M_phi_jk = D_jk cos(phi_j - phi_k) + I_j delta_jk, D = a' diag(m) a,
// and M = A' M_phi A. The Christoffel form C_phi_jk = D_jk sin(phi_j - phi_k) dphi_k makes
// dM_phi/dt - 2 C_phi skew, and the congruence with A keeps that. docs/model.md derives it.
//
// Speed: the constant A is applied by additions only (angles(), angles_transpose(),
// congruence()); every public function evaluates trig() once; small fixed loops carry
// `#pragma GCC unroll` (honoured by GCC and Clang), which roughly halves their cost.
#include "bipedpbc/model.hpp"

#include "bipedpbc/factorizations.hpp"
#include "bipedpbc/math.hpp"

#include <algorithm>

#include <Eigen/LU>
#include <cassert>
#include <cmath>

namespace bipedpbc {

namespace {
enum Phi { kStanceTibia = 0, kStanceFemur, kTorso, kSwingFemur, kSwingTibia };
}

Status Model::init(const Parameters& parameters) noexcept {
  if (parameters.check()) return Status::kInvalidArgument;
  setup(parameters);
  // As the throwing constructor (mass_check.hpp): a link with no inertia about the joint it turns
  // on leaves M singular and no dynamics defined. The largest diagonal over the smallest pivot of
  // M = L D L' bounds its condition from below: beyond 1e12 the robot is refused.
  for (const VecQ& q : {VecQ::Zero().eval(), VecQ::LinSpaced(-0.7, 0.9).eval()}) {
    const MatQ M = mass_matrix(q);
    Ldlt<kDof> f;
    if (!ldlt(M, f) || f.inv_d.maxCoeff() * M.diagonal().maxCoeff() > 1e12) return Status::kNotPositiveDefinite;
  }
  return Status::kOk;
}

void Model::setup(const Parameters& parameters) noexcept {
  params_ = parameters;
  const Link& T = params_.torso;
  const Link& F = params_.femur;
  const Link& S = params_.tibia;
  const double lt = S.length, lf = F.length;

  //      q1  q2  q3  q4  q5
  A_ << -1,  0,  1,  0,  1,   // stance tibia
        -1,  0,  0,  0,  1,   // stance femur
         0,  0,  0,  0,  1,   // torso
         0, -1,  0,  0,  1,   // swing femur
         0, -1,  0,  1,  1;   // swing tibia

  // a(i, k): CoM of link i as a combination of the link vectors (sin phi_k, cos phi_k).
  MatQ a;
  a << lt - S.com, 0, 0, 0, 0,             // stance tibia CoM (S.com from the knee)
       lt, lf - F.com, 0, 0, 0,            // stance femur CoM (F.com below the hip)
       lt, lf, T.com, 0, 0,                // torso CoM (T.com above the hip)
       lt, lf, 0, -F.com, 0,               // swing femur CoM
       lt, lf, 0, -lf, -S.com;             // swing tibia CoM
  VecQ m, I;
  m << S.mass, F.mass, T.mass, F.mass, S.mass;
  I << S.inertia, F.inertia, T.inertia, F.inertia, S.inertia;
  D_ = a.transpose() * m.asDiagonal() * a;
  I_ = I;
  b_ = a.transpose() * m;
  const double reflected = params_.rotor_inertia * params_.gear_ratio * params_.gear_ratio;
  rotor_ << reflected, reflected, reflected, reflected, 0.0;

  knee1_ << lt, 0, 0, 0, 0;
  hip_ << lt, lf, 0, 0, 0;
  top_ << lt, lf, T.length, 0, 0;
  knee2_ << lt, lf, 0, -lf, 0;
  foot2_ << lt, lf, 0, -lf, -lt;

#ifndef NDEBUG
  // angles(), angles_transpose() and congruence() hard-code A_: check them against it.
  for (int i = 0; i < kDof; ++i) {
    assert(angles(VecQ::Unit(i)) == A_.col(i));
    assert(angles_transpose(VecQ::Unit(i)) == A_.row(i).transpose());
    for (int j = 0; j < kDof; ++j) {
      MatQ E = MatQ::Zero();
      E(i, j) = 1.0;
      assert(congruence(E) == A_.transpose() * E * A_);
    }
  }
#endif
}

// ---- the constant angle map A, without multiplications (angles() in model.hpp) -------------

namespace {
// Z = A' X A: Y = X A column by column, then A' Y row by row (the columns of A are the patterns
// above; the last, all ones, is the sum of all five, formed from the partial sums).
void congruence_into(const MatQ& X, MatQ& Z) noexcept {
  MatQ Y;
  Y.col(0) = -(X.col(0) + X.col(1));
  Y.col(1) = -(X.col(3) + X.col(4));
  Y.col(2) = X.col(0);
  Y.col(3) = X.col(4);
  Y.col(4) = X.col(2) - Y.col(0) - Y.col(1);
  Z.row(0) = -(Y.row(0) + Y.row(1));
  Z.row(1) = -(Y.row(3) + Y.row(4));
  Z.row(2) = Y.row(0);
  Z.row(3) = Y.row(4);
  Z.row(4) = Y.row(2) - Z.row(0) - Z.row(1);
}

// A' W A with W_jk = -Sd_jk (a_j - a_k): dM/dq_i for a = A e_i, and dM/dt for a = A dq.
void mass_matrix_derivative_into(const MatQ& Sd, const VecQ& a, MatQ& dM) noexcept {
  MatQ W;
#pragma GCC unroll 5
  for (int j = 0; j < kDof; ++j) {
    W(j, j) = 0.0;
#pragma GCC unroll 5
    for (int k = j + 1; k < kDof; ++k) W(j, k) = W(k, j) = -Sd(j, k) * (a[j] - a[k]);
  }
  congruence_into(W, dM);
}

void mass_matrix_rate_into(const MatQ& Sd, const VecQ& dq, MatQ& dM) noexcept {
  // sum_i dq_i (A_ji - A_ki) = dphi_j - dphi_k with dphi = A (dq1..dq4, 0): dq5 cancels exactly.
  VecQ dqa = dq;
  dqa[4] = 0.0;
  mass_matrix_derivative_into(Sd, Model::angles(dqa), dM);
}
}  // namespace

MatQ Model::congruence(const MatQ& X) noexcept {
  MatQ Z;
  congruence_into(X, Z);
  return Z;
}

LinkTrig Model::trig(const VecQ& q) const noexcept {
  const VecQ phi = angles(q);
  LinkTrig t;
  math::sincos(phi.data(), t.s.data(), t.c.data(), kDof);
  return t;
}

LinkTrig Model::hip_trig(const VecQ& q) noexcept {
  const double phi_femur = q[4] - q[0], phi_tibia = phi_femur + q[2];  // as in angles()
  LinkTrig t;
  t.s.setZero();
  t.c.setZero();
  math::sincos(phi_tibia, t.s[0], t.c[0]);
  math::sincos(phi_femur, t.s[1], t.c[1]);
  return t;
}

Vec2 Model::point_position(const VecQ& coeff, const LinkTrig& t) const noexcept {
  return Vec2(coeff.dot(t.s), coeff.dot(t.c));
}

Mat2Q Model::point_jacobian(const VecQ& coeff, const LinkTrig& t) const noexcept {
  // d/dphi_k of coeff_k (sin, cos) = coeff_k (cos, -sin); then chain through phi = A q.
  Mat2Q J;
  J.row(0) = angles_transpose(coeff.cwiseProduct(t.c)).transpose();
  J.row(1) = -angles_transpose(coeff.cwiseProduct(t.s)).transpose();
  return J;
}

Points Model::points(const VecQ& q) const noexcept { return points_at(trig(q)); }

Points Model::points_at(const LinkTrig& t) const noexcept {
  return Points{Vec2::Zero(),           point_position(knee1_, t), point_position(hip_, t),
                point_position(top_, t), point_position(knee2_, t), point_position(foot2_, t)};
}

Vec2 Model::hip(const VecQ& q) const noexcept { return point_position(hip_, trig(q)); }
Vec2 Model::swing_foot(const VecQ& q) const noexcept { return point_position(foot2_, trig(q)); }
Mat2Q Model::swing_foot_jacobian(const VecQ& q) const noexcept {
  return point_jacobian(foot2_, trig(q));
}
Vec2 Model::swing_foot_velocity(const VecQ& q, const VecQ& dq) const noexcept {
  return swing_foot_jacobian(q) * dq;
}
Vec2 Model::center_of_mass(const VecQ& q) const noexcept {
  return point_position(b_, trig(q)) / params_.total_mass();
}
Mat2Q Model::center_of_mass_jacobian(const VecQ& q) const noexcept {
  return point_jacobian(b_, trig(q)) / params_.total_mass();
}

double Model::theta(const VecQ& q) const noexcept { return theta_at(hip_trig(q)); }

VecQ Model::theta_gradient(const VecQ& q) const noexcept {
  return theta_terms_at(hip_trig(q), VecQ::Zero()).grad;
}

double Model::theta_curvature(const VecQ& q, const VecQ& v) const noexcept {
  return theta_terms_at(hip_trig(q), v).curvature;
}

double Model::theta_at(const LinkTrig& t) const noexcept {
  const double a0 = hip_[kStanceTibia], a1 = hip_[kStanceFemur];
  return math::atan2(a0 * t.s[0] + a1 * t.s[1], a0 * t.c[0] + a1 * t.c[1]);
}

Model::ThetaTerms Model::theta_terms_at(const LinkTrig& t, const VecQ& v) const noexcept {
  // The hip is a0 (sin, cos)(phi0) + a1 (sin, cos)(phi1) (stance tibia and femur) and
  // theta = atan2(x, z). Along q + e v: x' = sum_k a_k cos(phi_k) phi_k',
  // x'' = -sum_k a_k sin(phi_k) phi_k'^2 (phi'' = 0), likewise z with (cos, -sin).
  const double a0 = hip_[kStanceTibia], a1 = hip_[kStanceFemur];
  const double x = a0 * t.s[0] + a1 * t.s[1], z = a0 * t.c[0] + a1 * t.c[1];
  const double inv_r2 = 1.0 / (x * x + z * z);
  const double xc0 = a0 * t.c[0], xc1 = a1 * t.c[1];  // dx/dphi_k
  const double zs0 = -a0 * t.s[0], zs1 = -a1 * t.s[1];  // dz/dphi_k
  ThetaTerms r;
  r.theta = math::atan2(x, z);  // theta_at(t), from the hip at hand
  // d theta/dphi_k = (z dx/dphi_k - x dz/dphi_k) / r2 for k = 0, 1, then through A'.
  const double g0 = (z * xc0 - x * zs0) * inv_r2, g1 = (z * xc1 - x * zs1) * inv_r2;
  r.grad << -(g0 + g1), 0.0, g0, 0.0, g0 + g1;
  const double dphi1 = v[4] - v[0], dphi0 = dphi1 + v[2];  // as in angles()
  const double dx = xc0 * dphi0 + xc1 * dphi1, dz = zs0 * dphi0 + zs1 * dphi1;
  const double w0 = a0 * dphi0 * dphi0, w1 = a1 * dphi1 * dphi1;
  const double ddx = -(w0 * t.s[0] + w1 * t.s[1]), ddz = -(w0 * t.c[0] + w1 * t.c[1]);
  const double cross = z * dx - x * dz;
  r.curvature = ((z * ddx - x * ddz) - 2.0 * cross * (x * dx + z * dz) * inv_r2) * inv_r2;
  return r;
}

Vec2 Model::center_of_mass_acceleration(const VecQ& q, const VecQ& dq,
                                        const VecQ& ddq) const noexcept {
  return weighted_com_acceleration_at(trig(q), dq, ddq) / params_.total_mass();
}

Vec2 Model::weighted_com_acceleration_at(const LinkTrig& t, const VecQ& dq, const VecQ& ddq) const noexcept {
  // m c = sum_k b_k (sin, cos)(phi_k): m c'' = sum_k b_k [phi_k'' (cos, -sin) - phi_k'^2 (sin, cos)]
  const VecQ w1 = angles(ddq).cwiseProduct(b_);
  const VecQ w2 = angles(dq).cwiseAbs2().cwiseProduct(b_);
  return Vec2(w1.dot(t.c) - w2.dot(t.s), -w1.dot(t.s) - w2.dot(t.c));
}

Vec2 Model::stance_force(const VecQ& q, const VecQ& dq, const VecQ& ddq) const noexcept {
  return stance_force_at(trig(q), dq, ddq);
}

Vec2 Model::stance_force_at(const LinkTrig& t, const VecQ& dq, const VecQ& ddq) const noexcept {
  Vec2 f = weighted_com_acceleration_at(t, dq, ddq);
  f.y() += params_.total_mass() * params_.gravity;
  return f;
}

MatQ Model::mass_matrix(const VecQ& q) const noexcept { return mass_matrix_at(trig(q)); }

MatQ Model::mass_matrix_at(const LinkTrig& t) const noexcept {
  MatQ M;
  mass_matrix_into(t, M);
  return M;
}

void Model::mass_matrix_into(const LinkTrig& t, MatQ& M) const noexcept {
  MatQ Mphi;
#pragma GCC unroll 5
  for (int j = 0; j < kDof; ++j) {
    Mphi(j, j) = D_(j, j) + I_[j];
#pragma GCC unroll 5
    for (int k = j + 1; k < kDof; ++k) {
      Mphi(j, k) = Mphi(k, j) = D_(j, k) * (t.c[j] * t.c[k] + t.s[j] * t.s[k]);
    }
  }
  congruence_into(Mphi, M);
  M.diagonal() += rotor_;
}

MatQ Model::sine_weights(const LinkTrig& t) const noexcept {
  MatQ Sd;
  sine_weights_into(t, Sd);
  return Sd;
}

void Model::sine_weights_into(const LinkTrig& t, MatQ& Sd) const noexcept {
  // D_jk sin(phi_j - phi_k), antisymmetric
#pragma GCC unroll 5
  for (int j = 0; j < kDof; ++j) {
    Sd(j, j) = 0.0;
#pragma GCC unroll 5
    for (int k = j + 1; k < kDof; ++k) {
      Sd(j, k) = D_(j, k) * (t.s[j] * t.c[k] - t.c[j] * t.s[k]);
      Sd(k, j) = -Sd(j, k);
    }
  }
}

void Model::mass_matrix_partials(const VecQ& q, std::array<MatQ, kActuated>& dM) const noexcept {
  mass_matrix_partials_at(trig(q), dM);
}

void Model::mass_matrix_partials_at(const LinkTrig& t, std::array<MatQ, kActuated>& dM) const noexcept {
  const MatQ Sd = sine_weights(t);
#pragma GCC unroll 5
  for (int i = 0; i < kActuated; ++i)  // dM_phi_jk/dq_i = -D_jk sin(phi_j - phi_k) (A_ji - A_ki)
    mass_matrix_derivative_into(Sd, angles(VecQ::Unit(i)), dM[i]);
}

MatQ Model::mass_matrix_rate_at(const LinkTrig& t, const VecQ& dq) const noexcept {
  return mass_matrix_rate_at(sine_weights(t), dq);
}

MatQ Model::mass_matrix_rate_at(const MatQ& Sd, const VecQ& dq) noexcept {
  MatQ dM;
  mass_matrix_rate_into(Sd, dq, dM);
  return dM;
}

MatQ Model::coriolis_matrix(const VecQ& q, const VecQ& dq) const noexcept {
  const MatQ Sd = sine_weights(trig(q));
  const VecQ dphi = angles(dq);
  return congruence(Sd * dphi.asDiagonal());  // C_phi_jk = D_jk sin(phi_j - phi_k) dphi_k
}

VecQ Model::coriolis_vector(const VecQ& q, const VecQ& dq) const noexcept {
  return coriolis_vector_at(trig(q), dq);
}

VecQ Model::coriolis_vector_at(const LinkTrig& t, const VecQ& dq) const noexcept {
  return angles_transpose(sine_weights(t) * angles(dq).cwiseAbs2());
}

VecQ Model::gravity_vector(const VecQ& q) const noexcept { return gravity_vector_at(trig(q)); }

VecQ Model::gravity_vector_at(const LinkTrig& t) const noexcept {
  return angles_transpose(-params_.gravity * b_.cwiseProduct(t.s));
}

VecQ Model::bias_forces_at(const LinkTrig& t, const VecQ& dq) const noexcept {
  return bias_forces_at(t, sine_weights(t), dq);
}

VecQ Model::bias_forces_at(const LinkTrig& t, const MatQ& Sd, const VecQ& dq) const noexcept {
  return angles_transpose(Sd * angles(dq).cwiseAbs2() - params_.gravity * b_.cwiseProduct(t.s));
}

ModelTerms Model::terms(const VecQ& q, const VecQ& dq, unsigned need) const noexcept {
  ModelTerms m;
  m.trig = trig(q);
  complete_terms(m, dq, 0, need);
  return m;
}

void Model::complete_terms(ModelTerms& m, const VecQ& dq, unsigned have, unsigned need) const noexcept {
  need &= ~have;
  if (need & ModelTerms::kTheta) {
    const ThetaTerms th = theta_terms_at(m.trig, dq);
    m.theta = th.theta;
    m.theta_grad = th.grad;
    m.dtheta = th.grad.dot(dq);
    m.theta_curvature = th.curvature;
  }
  // dM/dt needs the sine weights as well: formed once for it and the bias ([6] reads both).
  const bool make_weights = (need & (ModelTerms::kSineWeights | ModelTerms::kMassRate)) && !(have & ModelTerms::kSineWeights);
  if (make_weights) sine_weights_into(m.trig, m.Sd);
  const bool weights = make_weights || (have & ModelTerms::kSineWeights);
  if (need & ModelTerms::kBias)  // the same bits with the weights at hand or without
    m.bias = weights ? bias_forces_at(m.trig, m.Sd, dq) : bias_forces_at(m.trig, dq);
  if (need & ModelTerms::kMass) mass_matrix_into(m.trig, m.M);
  if (need & (ModelTerms::kMassFactor & ~ModelTerms::kMass)) m.mass_factored = ldlt(m.M, m.mass_factor);
  if (need & ModelTerms::kMassRate) mass_matrix_rate_into(m.Sd, dq, m.dM);
  if (need & ModelTerms::kGravity) m.gravity = gravity_vector_at(m.trig);
}

VecQ Model::acceleration_at(const ModelTerms& m, const VecU& u) noexcept {
  return solve_dynamics(m.mass_factor, m.bias, u);
}

double Model::kinetic_energy(const VecQ& q, const VecQ& dq) const noexcept {
  return 0.5 * dq.dot(mass_matrix(q) * dq);
}

double Model::potential_energy(const VecQ& q) const noexcept {
  return params_.gravity * b_.dot(trig(q).c);
}

double Model::angular_momentum(const VecQ& q, const VecQ& dq) const noexcept {
  return mass_matrix(q).row(4).dot(dq);
}

Status Model::forward_dynamics(const VecQ& q, const VecQ& dq, const VecU& u,
                               VecQ& ddq) const noexcept {
  Ldlt<kDof> f;
  return forward_dynamics_at(trig(q), dq, u, ddq, f);
}

Status Model::forward_dynamics(const VecQ& q, const VecQ& dq, const VecU& u, VecQ& ddq,
                               Vec2& stance_force) const noexcept {
  const LinkTrig t = trig(q);
  Ldlt<kDof> f;
  const Status s = forward_dynamics_at(t, dq, u, ddq, f);
  stance_force = stance_force_at(t, dq, ddq);
  return s;
}

Status Model::forward_dynamics_at(const LinkTrig& t, const VecQ& dq, const VecU& u, VecQ& ddq,
                                  Ldlt<kDof>& f) const noexcept {
  if (!ldlt(mass_matrix_at(t), f)) return Status::kNotPositiveDefinite;
  ddq = acceleration_at(t, f, dq, u);
  return ddq.allFinite() ? Status::kOk : Status::kNotFinite;
}

inline VecQ Model::solve_dynamics(const Ldlt<kDof>& f, const VecQ& bias, const VecU& u) noexcept {
  VecQ rhs = -bias;
  rhs.head<kActuated>() += u;
  return ldlt_solve(f, rhs);
}

VecQ Model::acceleration_at(const LinkTrig& t, const Ldlt<kDof>& f, const VecQ& dq, const VecU& u) const noexcept {
  return solve_dynamics(f, bias_forces_at(t, dq), u);
}

// The time derivative of M ddq + h = B u with u held is M dddq + (dM/dt) ddq + dh/dt = 0. In
// phi = A q, M = A' M_phi A + rotor and h = A' (Sd dphi^2 - g b o sin phi), with
// (dM_phi/dt)_jk = -Sd_jk (dphi_j - dphi_k) and Cd_jk = D_jk cos(phi_j - phi_k):
//   (dM/dt) ddq + dh/dt = A' [(dM_phi/dt) ddphi + 2 Sd (dphi o ddphi)]                (linear in ddq)
//                       + A' [(Cd o (dphi_j - dphi_k)) dphi^2 - g b o cos(phi) o dphi]   (not)
VecQ Model::rate_terms_linear_in_ddq(const MatQ& Sd, const VecQ& dphi, const VecQ& ddphi) noexcept {
  VecQ r;
#pragma GCC unroll 5
  for (int j = 0; j < kDof; ++j) {
    double sum = 0.0;
#pragma GCC unroll 5
    for (int k = 0; k < kDof; ++k) sum += Sd(j, k) * ((dphi[k] - dphi[j]) * ddphi[k] + 2.0 * dphi[k] * ddphi[k]);
    r[j] = sum;
  }
  return angles_transpose(r);
}

VecQ Model::rate_terms_free_of_ddq(const LinkTrig& t, const VecQ& dphi) const noexcept {
  VecQ r;
#pragma GCC unroll 5
  for (int j = 0; j < kDof; ++j) {
    double sum = -params_.gravity * b_[j] * t.c[j] * dphi[j];
#pragma GCC unroll 5
    for (int k = 0; k < kDof; ++k)
      if (k != j) sum += D_(j, k) * (t.c[j] * t.c[k] + t.s[j] * t.s[k]) * (dphi[j] - dphi[k]) * dphi[k] * dphi[k];
    r[j] = sum;
  }
  return angles_transpose(r);
}

// The second time derivative, u held: M ddddq + A' R = 0 with (w = dphi, a = ddphi, j = dddphi,
// dw_jk = w_j - w_k, da_jk = a_j - a_k; the diagonals of M_phi are constant)
//   R_j = sum_k [(d2M_phi/dt2)_jk a_k + 2 (dM_phi/dt)_jk j_k + (d2Sd/dt2)_jk w_k^2 + 4 (dSd/dt)_jk w_k a_k
//                + 2 Sd_jk a_k^2 + 2 Sd_jk w_k j_k] + d2/dt2 (-g b_j sin phi_j),
//   (dM_phi/dt)_jk = -Sd_jk dw_jk,  (d2M_phi/dt2)_jk = -Cd_jk dw_jk^2 - Sd_jk da_jk,
//   (dSd/dt)_jk = Cd_jk dw_jk,      (d2Sd/dt2)_jk = -Sd_jk dw_jk^2 + Cd_jk da_jk.
// Across a torque step at fixed (q, dq), a jumps by alpha and j by beta, so
//   dR_j = sum_k Sd_jk [3 (a+_k^2 - a-_k^2) - (a+_j a+_k - a-_j a-_k) + 2 (w_k - dw_jk) beta_k]
//        + sum_k Cd_jk [(alpha_j - alpha_k) w_k^2 + (4 w_k - dw_jk) dw_jk alpha_k] - g b_j cos(phi_j) alpha_j,
// returned as A' dR (the trigonometry, Sd and the factor of M are those of the state: no second
// evaluation, as a finite difference of the jerk would need).
VecQ Model::snap_jump_terms(const LinkTrig& t, const MatQ& Sd, const VecQ& w, const VecQ& a_after,
                            const VecQ& a_before, const VecQ& alpha, const VecQ& beta) const noexcept {
  VecQ r;
#pragma GCC unroll 5
  for (int j = 0; j < kDof; ++j) {
    double sum = -params_.gravity * b_[j] * t.c[j] * alpha[j];
#pragma GCC unroll 5
    for (int k = 0; k < kDof; ++k) {
      if (k == j) continue;
      const double dw = w[j] - w[k];
      const double Cd = D_(j, k) * (t.c[j] * t.c[k] + t.s[j] * t.s[k]);
      sum += Sd(j, k) * (3.0 * (a_after[k] * a_after[k] - a_before[k] * a_before[k]) -
                         (a_after[j] * a_after[k] - a_before[j] * a_before[k]) + 2.0 * (w[k] - dw) * beta[k]) +
             Cd * ((alpha[j] - alpha[k]) * w[k] * w[k] + (4.0 * w[k] - dw) * dw * alpha[k]);
    }
    r[j] = sum;
  }
  return angles_transpose(r);
}

VecQ Model::jerk_at(const LinkTrig& t, const Ldlt<kDof>& f, const MatQ& Sd, const VecQ& dq, const VecQ& ddq) const noexcept {
  const VecQ dphi = angles(dq);
  return -ldlt_solve(f, rate_terms_linear_in_ddq(Sd, dphi, angles(ddq)) + rate_terms_free_of_ddq(t, dphi));
}

Status Model::jerk(const VecQ& q, const VecQ& dq, const VecU& u, VecQ& ddq, VecQ& dddq) const noexcept {
  const LinkTrig t = trig(q);
  Ldlt<kDof> f;
  const Status s = forward_dynamics_at(t, dq, u, ddq, f);
  if (s == Status::kNotPositiveDefinite) return s;
  dddq = jerk_at(t, f, sine_weights(t), dq, ddq);
  return s == Status::kOk && dddq.allFinite() ? Status::kOk : Status::kNotFinite;
}

Status Model::torque_step(const VecQ& q, const VecQ& dq, const VecU& u_before, const VecU& u_after,
                          TorqueStep& r) const noexcept {
  return torque_step_at(terms(q, dq, ModelTerms::kTorqueStep), dq, u_before, u_after, r);
}

Status Model::torque_step_at(const ModelTerms& m, const VecQ& dq, const VecU& u_before, const VecU& u_after,
                             TorqueStep& r) const noexcept {
  if (!m.mass_factored) return Status::kNotPositiveDefinite;
  const LinkTrig& t = m.trig;
  const Ldlt<kDof>& f = m.mass_factor;
  r.ddq = solve_dynamics(f, m.bias, u_after);
  if (!r.ddq.allFinite()) return Status::kNotFinite;
  r.stance_force = stance_force_at(t, dq, r.ddq);
  // Jumps of ddq and of the jerk: only the terms linear in ddq change with u.
  VecQ b = VecQ::Zero();
  b.head<kActuated>() = u_after - u_before;
  const VecQ d_ddq = ldlt_solve(f, b);
  const MatQ& Sd = m.Sd;
  const VecQ d_dddq = -ldlt_solve(f, rate_terms_linear_in_ddq(Sd, angles(dq), angles(d_ddq)));
  // Jump of d/dt dddq, exact: both motions leave (q, dq) with the same dq (snap_jump_terms).
  const VecQ ddq_before = r.ddq - d_ddq;
  const VecQ d_ddddq = -ldlt_solve(f, snap_jump_terms(t, Sd, angles(dq), angles(r.ddq), angles(ddq_before),
                                                      angles(d_ddq), angles(d_dddq)));
  r.d1 << VecQ::Zero(), d_ddq;
  r.d2 << d_ddq, d_dddq;
  r.d3 << d_dddq, d_ddddq;
  return r.d3.allFinite() && r.d2.allFinite() ? Status::kOk : Status::kNotFinite;
}

VecQ Model::relabel(const VecQ& q) noexcept {
  VecQ r;
  r << q[1], q[0], q[3], q[2], q[4];
  return r;
}

Status Model::impact(const VecQ& q, const VecQ& dq, ImpactResult& r) const noexcept {
  // Extended coordinates (q, p0), p0 the stance-foot position. With the striking foot at
  // p0 + f(q): Me (dqe+ - dqe-) = E' F and E dqe+ = 0, E = [J_foot, I2], solved together.
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  const LinkTrig t = trig(q);
  const double mtot = params_.total_mass();
  const Mat2Q mJc = point_jacobian(b_, t);  // m_total * CoM Jacobian
  const Mat2Q Jf = point_jacobian(foot2_, t);

  Mat9 K = Mat9::Zero();
  K.topLeftCorner<5, 5>() = mass_matrix_at(t);
  K.block<5, 2>(0, 5) = mJc.transpose();
  K.block<2, 5>(5, 0) = mJc;
  K.block<2, 2>(5, 5) = mtot * Eigen::Matrix2d::Identity();
  K.block<5, 2>(0, 7) = -Jf.transpose();
  K.block<2, 2>(5, 7) = -Eigen::Matrix2d::Identity();
  K.block<2, 5>(7, 0) = Jf;
  K.block<2, 2>(7, 5) = Eigen::Matrix2d::Identity();

  Vec9 rhs = Vec9::Zero();
  rhs.head<5>() = K.topLeftCorner<5, 5>() * dq;  // pre-impact: stance foot at rest
  rhs.segment<2>(5) = mJc * dq;
  const Vec9 x = K.partialPivLu().solve(rhs);

  r.q_plus = relabel(q);
  r.dq_plus = relabel(x.head<5>());
  r.liftoff_velocity = x.segment<2>(5);
  r.impulse = x.segment<2>(7);
  return x.allFinite() ? Status::kOk : Status::kNotFinite;
}

}  // namespace bipedpbc
