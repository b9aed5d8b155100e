// Five-link biped dynamics in absolute link angles phi = A q. Each CoM is a sum of link
// vectors, c_i = sum_k a_ik (sin phi_k, cos phi_k), so the kinetic energy is
// 1/2 dphi' M_phi dphi with M_phi_jk = D_jk cos(phi_j - phi_k) + I_j delta_jk, D = a' diag(m) a,
// and M = A' M_phi A. The Christoffel form C_phi_jk = D_jk sin(phi_j - phi_k) dphi_k makes
// dM_phi/dt - 2 C_phi skew, and the congruence with A keeps that. docs/model.md derives it.
#include "bipedpbc/model.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

namespace bipedpbc {

const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kNotPositiveDefinite: return "matrix not positive definite";
    case Status::kNotFinite: return "not finite";
    case Status::kSolverFailure: return "solver failure";
  }
  return "unknown status";
}

namespace {
enum Phi { kStanceTibia = 0, kStanceFemur, kTorso, kSwingFemur, kSwingTibia };
}

Model::Model(const Parameters& parameters) : params_(parameters) {
  params_.validate();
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
  Mat5 a;
  a << lt - S.com, 0, 0, 0, 0,             // stance tibia CoM (S.com from the knee)
       lt, lf - F.com, 0, 0, 0,            // stance femur CoM (F.com below the hip)
       lt, lf, T.com, 0, 0,                // torso CoM (T.com above the hip)
       lt, lf, 0, -F.com, 0,               // swing femur CoM
       lt, lf, 0, -lf, -S.com;             // swing tibia CoM
  Vec5 m, I;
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
}

Model::Trig Model::trig(const Vec5& q) const noexcept {
  const Vec5 phi = A_ * q;
  Trig t;
  for (int k = 0; k < 5; ++k) {
    t.s[k] = std::sin(phi[k]);
    t.c[k] = std::cos(phi[k]);
  }
  return t;
}

Vec2 Model::point_position(const Vec5& coeff, const Trig& t) const noexcept {
  return Vec2(coeff.dot(t.s), coeff.dot(t.c));
}

Mat25 Model::point_jacobian(const Vec5& coeff, const Trig& t) const noexcept {
  // d/dphi_k of coeff_k (sin, cos) = coeff_k (cos, -sin); then chain through phi = A q.
  Mat25 Jphi;
  Jphi.row(0) = coeff.cwiseProduct(t.c).transpose();
  Jphi.row(1) = -coeff.cwiseProduct(t.s).transpose();
  return Jphi * A_;
}

Points Model::points(const Vec5& q) const noexcept {
  const Trig t = trig(q);
  return Points{Vec2::Zero(),           point_position(knee1_, t), point_position(hip_, t),
                point_position(top_, t), point_position(knee2_, t), point_position(foot2_, t)};
}

Vec2 Model::hip(const Vec5& q) const noexcept { return point_position(hip_, trig(q)); }
Vec2 Model::swing_foot(const Vec5& q) const noexcept { return point_position(foot2_, trig(q)); }
Mat25 Model::swing_foot_jacobian(const Vec5& q) const noexcept {
  return point_jacobian(foot2_, trig(q));
}
Vec2 Model::swing_foot_velocity(const Vec5& q, const Vec5& dq) const noexcept {
  return swing_foot_jacobian(q) * dq;
}
Vec2 Model::center_of_mass(const Vec5& q) const noexcept {
  return point_position(b_, trig(q)) / params_.total_mass();
}
Mat25 Model::center_of_mass_jacobian(const Vec5& q) const noexcept {
  return point_jacobian(b_, trig(q)) / params_.total_mass();
}

double Model::theta(const Vec5& q) const noexcept {
  const Vec2 h = hip(q);
  return std::atan2(h.x(), h.y());
}

Vec5 Model::theta_gradient(const Vec5& q) const noexcept {
  const Trig t = trig(q);
  const Vec2 h = point_position(hip_, t);
  const Mat25 J = point_jacobian(hip_, t);
  return (h.y() * J.row(0) - h.x() * J.row(1)).transpose() / h.squaredNorm();
}

double Model::theta_curvature(const Vec5& q, const Vec5& v) const noexcept {
  // theta = atan2(x, z) of the hip; along q + e v: x' = J_x v, x'' = -sum_k a_k sin(phi_k) phi_k'^2.
  const Trig t = trig(q);
  const Vec2 h = point_position(hip_, t);
  const Vec2 d = point_jacobian(hip_, t) * v;
  const Vec5 w = (A_ * v).cwiseAbs2().cwiseProduct(hip_);
  const Vec2 dd(-w.dot(t.s), -w.dot(t.c));
  const double r2 = h.squaredNorm();
  const double cross = h.y() * d.x() - h.x() * d.y();
  return (h.y() * dd.x() - h.x() * dd.y()) / r2 - 2.0 * cross * h.dot(d) / (r2 * r2);
}

Vec2 Model::center_of_mass_acceleration(const Vec5& q, const Vec5& dq,
                                        const Vec5& ddq) const noexcept {
  // c = sum_k b_k (sin, cos)(phi_k) / m: c'' = sum_k b_k [phi_k'' (cos, -sin) - phi_k'^2 (sin, cos)] / m
  const Trig t = trig(q);
  const Vec5 w1 = (A_ * ddq).cwiseProduct(b_);
  const Vec5 w2 = (A_ * dq).cwiseAbs2().cwiseProduct(b_);
  return Vec2(w1.dot(t.c) - w2.dot(t.s), -w1.dot(t.s) - w2.dot(t.c)) / params_.total_mass();
}

Vec2 Model::stance_force(const Vec5& q, const Vec5& dq, const Vec5& ddq) const noexcept {
  Vec2 f = center_of_mass_acceleration(q, dq, ddq);
  f.y() += params_.gravity;
  return params_.total_mass() * f;
}

Mat5 Model::mass_matrix(const Vec5& q) const noexcept {
  const Trig t = trig(q);
  Mat5 Mphi;
  for (int j = 0; j < 5; ++j) {
    Mphi(j, j) = D_(j, j) + I_[j];
    for (int k = j + 1; k < 5; ++k) {
      Mphi(j, k) = Mphi(k, j) = D_(j, k) * (t.c[j] * t.c[k] + t.s[j] * t.s[k]);
    }
  }
  Mat5 M = A_.transpose() * Mphi * A_;
  M.diagonal() += rotor_;
  return M;
}

void Model::mass_matrix_partials(const Vec5& q, std::array<Mat5, 4>& dM) const noexcept {
  const Trig t = trig(q);
  Mat5 Sd;  // D_jk sin(phi_j - phi_k), antisymmetric
  for (int j = 0; j < 5; ++j) {
    Sd(j, j) = 0.0;
    for (int k = j + 1; k < 5; ++k) {
      Sd(j, k) = D_(j, k) * (t.s[j] * t.c[k] - t.c[j] * t.s[k]);
      Sd(k, j) = -Sd(j, k);
    }
  }
  for (int i = 0; i < 4; ++i) {
    // dM_phi_jk/dq_i = -D_jk sin(phi_j - phi_k) (A_ji - A_ki)
    Mat5 dMphi;
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) dMphi(j, k) = -Sd(j, k) * (A_(j, i) - A_(k, i));
    dM[i] = A_.transpose() * dMphi * A_;
  }
}

Mat5 Model::coriolis_matrix(const Vec5& q, const Vec5& dq) const noexcept {
  const Trig t = trig(q);
  const Vec5 dphi = A_ * dq;
  Mat5 Cphi;
  for (int j = 0; j < 5; ++j)
    for (int k = 0; k < 5; ++k)
      Cphi(j, k) = D_(j, k) * (t.s[j] * t.c[k] - t.c[j] * t.s[k]) * dphi[k];
  return A_.transpose() * Cphi * A_;
}

Vec5 Model::coriolis_vector(const Vec5& q, const Vec5& dq) const noexcept {
  const Trig t = trig(q);
  const Vec5 dphi = A_ * dq;
  const Vec5 dphi2 = dphi.cwiseAbs2();
  Vec5 cphi;
  for (int j = 0; j < 5; ++j) {
    double acc = 0.0;
    for (int k = 0; k < 5; ++k) acc += D_(j, k) * (t.s[j] * t.c[k] - t.c[j] * t.s[k]) * dphi2[k];
    cphi[j] = acc;
  }
  return A_.transpose() * cphi;
}

Vec5 Model::gravity_vector(const Vec5& q) const noexcept {
  const Trig t = trig(q);
  return A_.transpose() * (-params_.gravity * b_.cwiseProduct(t.s));
}

double Model::kinetic_energy(const Vec5& q, const Vec5& dq) const noexcept {
  return 0.5 * dq.dot(mass_matrix(q) * dq);
}

double Model::potential_energy(const Vec5& q) const noexcept {
  return params_.gravity * b_.dot(trig(q).c);
}

double Model::angular_momentum(const Vec5& q, const Vec5& dq) const noexcept {
  return mass_matrix(q).row(4).dot(dq);
}

Status Model::forward_dynamics(const Vec5& q, const Vec5& dq, const Vec4& u,
                               Vec5& ddq) const noexcept {
  const Eigen::LLT<Mat5> llt(mass_matrix(q));
  if (llt.info() != Eigen::Success) return Status::kNotPositiveDefinite;
  Vec5 rhs = -coriolis_vector(q, dq) - gravity_vector(q);
  rhs.head<4>() += u;
  ddq = llt.solve(rhs);
  return ddq.allFinite() ? Status::kOk : Status::kNotFinite;
}

Vec5 Model::relabel(const Vec5& q) noexcept {
  Vec5 r;
  r << q[1], q[0], q[3], q[2], q[4];
  return r;
}

ImpactResult Model::impact(const Vec5& q, const Vec5& dq) const noexcept {
  // Extended coordinates (q, p0), p0 the stance-foot position. With the striking foot at
  // p0 + f(q): Me (dqe+ - dqe-) = E' F and E dqe+ = 0, E = [J_foot, I2], solved together.
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  const Trig t = trig(q);
  const double mtot = params_.total_mass();
  const Mat25 mJc = point_jacobian(b_, t);  // m_total * CoM Jacobian
  const Mat25 Jf = point_jacobian(foot2_, t);

  Mat9 K = Mat9::Zero();
  K.topLeftCorner<5, 5>() = mass_matrix(q);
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

  ImpactResult r;
  r.q_plus = relabel(q);
  r.dq_plus = relabel(x.head<5>());
  r.liftoff_velocity = x.segment<2>(5);
  r.impulse = x.segment<2>(7);
  r.status = x.allFinite() ? Status::kOk : Status::kNotFinite;
  return r;
}

}  // namespace bipedpbc
