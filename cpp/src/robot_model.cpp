// RobotModel<N>: the constants of the equations from a robot description, and the equations in
// their general matrix form (Model writes RABBIT's out by hand; robot_model.hpp says how they
// relate). Index maps, with k links per leg:
//   q:   stance joint e at 2(e-1), swing joint e at 2(e-1)+1 (e = 1 the hip), torso at N-1;
//   phi: the stance leg's link at depth d (d = 1 at the hip) at k-d, the torso at k, the swing
//        leg's link at depth d at k+d.
#include "bipedpbc/robot_model.hpp"

#include <string>
#include <utility>

#include <Eigen/LU>

#include "bipedpbc/errors.hpp"
#include "bipedpbc/factorizations.hpp"
#include "bipedpbc/math.hpp"
#include "mass_check.hpp"

namespace bipedpbc {

template <int N>
RobotModel<N>::RobotModel(const RobotDescription& description) : desc_(description) {
  desc_.validate();
  if (desc_.dof() != N)
    throw Error("robot '" + desc_.name + "' has " + std::to_string(desc_.dof()) + " degrees of freedom, not " +
                std::to_string(N));
  constexpr int k = kLegLinks;
  auto stance = [&](int d) -> const Link& { return desc_.stance_leg[d - 1].link; };
  auto swing = [&](int d) -> const Link& { return desc_.swing_leg[d - 1].link; };
  auto sign = [](int e) { return e % 2 ? -1.0 : 1.0; };  // hip -, knee +, ankle -

  A_.setZero();
  A_.col(N - 1).setOnes();
  for (int d = 1; d <= k; ++d)
    for (int e = 1; e <= d; ++e) {
      A_(k - d, 2 * (e - 1)) = sign(e);
      A_(k + d, 2 * (e - 1) + 1) = sign(e);
    }

  // Vectors from the stance foot: up the stance leg (phi 0..k-1), then the torso or down the
  // swing leg. L(p) is the length of the link at phi index p.
  auto length = [&](int p) { return p < k ? stance(k - p).length : p == k ? desc_.torso.length : swing(p - k).length; };
  Vec hip = Vec::Zero();
  for (int p = 0; p < k; ++p) hip[p] = length(p);
  a_.setZero();
  Vec m, I;
  for (int p = 0; p < k; ++p) {  // stance link at depth k - p: its lower end, then up to the CoM
    const Link& l = stance(k - p);
    for (int r = 0; r < p; ++r) a_(p, r) = length(r);
    a_(p, p) = l.length - l.com;
    m[p] = l.mass;
    I[p] = l.inertia;
  }
  a_.row(k) = hip.transpose();
  a_(k, k) = desc_.torso.com;
  m[k] = desc_.torso.mass;
  I[k] = desc_.torso.inertia;
  for (int d = 1; d <= k; ++d) {  // swing link at depth d: down from the hip to its upper end, then the CoM
    const Link& l = swing(d);
    a_.row(k + d) = hip.transpose();
    for (int r = 1; r < d; ++r) a_(k + d, k + r) = -length(k + r);
    a_(k + d, k + d) = -l.com;
    m[k + d] = l.mass;
    I[k + d] = l.inertia;
  }
  D_ = a_.transpose() * m.asDiagonal() * a_;
  I_ = I;
  b_ = a_.transpose() * m;
  total_mass_ = m.sum();
  gravity_ = desc_.gravity;
  rotor_.setConstant(desc_.rotor_inertia * desc_.gear_ratio * desc_.gear_ratio);
  rotor_[N - 1] = 0.0;

  // Named points (RobotDescription::point_names order).
  points_.setZero();
  for (int e = k; e >= 2; --e)  // stance joint e: the upper end of the stance link at depth e
    for (int p = 0; p <= k - e; ++p) points_(1 + k - e, p) = length(p);
  points_.row(k) = hip.transpose();
  points_.row(k + 1) = hip.transpose();
  points_(k + 1, k) = desc_.torso.length;
  for (int e = 2; e <= k + 1; ++e) {  // swing joint e (e = k + 1: the foot): the lower end of link e - 1
    points_.row(k + e) = hip.transpose();
    for (int r = 1; r < e; ++r) points_(k + e, k + r) = -length(k + r);
  }
  for (const Vec& q : {Vec::Zero().eval(), Vec::LinSpaced(-0.7, 0.9).eval()})
    detail::require_positive_mass_matrix(mass_matrix(q), "robot '" + desc_.name + "'");
}

template <int N>
typename RobotModel<N>::Trig RobotModel<N>::trig(const Vec& q) const noexcept {
  const Vec phi = A_ * q;
  Trig t;
  math::sincos(phi.data(), t.s.data(), t.c.data(), N);
  return t;
}

template <int N>
typename RobotModel<N>::Mat2 RobotModel<N>::jacobian(const Vec& coeff, const Trig& t) const noexcept {
  Mat2 J;
  J.row(0) = (A_.transpose() * coeff.cwiseProduct(t.c)).transpose();
  J.row(1) = -(A_.transpose() * coeff.cwiseProduct(t.s)).transpose();
  return J;
}

template <int N>
std::array<Vec2, RobotModel<N>::kPoints> RobotModel<N>::points(const Vec& q) const noexcept {
  const Trig t = trig(q);
  std::array<Vec2, kPoints> r;
  for (int p = 0; p < kPoints; ++p) r[p] = position(points_.row(p).transpose(), t);
  return r;
}

template <int N>
std::array<Vec2, N> RobotModel<N>::link_coms(const Vec& q) const noexcept {
  const Trig t = trig(q);
  std::array<Vec2, N> r;
  for (int i = 0; i < N; ++i) r[i] = position(a_.row(i).transpose(), t);
  return r;
}

template <int N>
Vec2 RobotModel<N>::hip(const Vec& q) const noexcept {
  return position(points_.row(kLegLinks).transpose(), trig(q));
}

template <int N>
Vec2 RobotModel<N>::swing_foot(const Vec& q) const noexcept {
  return position(points_.row(kPoints - 1).transpose(), trig(q));
}

template <int N>
typename RobotModel<N>::Mat2 RobotModel<N>::swing_foot_jacobian(const Vec& q) const noexcept {
  return jacobian(points_.row(kPoints - 1).transpose(), trig(q));
}

template <int N>
Vec2 RobotModel<N>::center_of_mass(const Vec& q) const noexcept {
  return position(b_, trig(q)) / total_mass_;
}

template <int N>
typename RobotModel<N>::Mat2 RobotModel<N>::center_of_mass_jacobian(const Vec& q) const noexcept {
  return jacobian(b_, trig(q)) / total_mass_;
}

template <int N>
double RobotModel<N>::theta(const Vec& q) const noexcept {
  const Vec2 h = hip(q);
  return math::atan2(h.x(), h.y());
}

template <int N>
typename RobotModel<N>::Vec RobotModel<N>::theta_gradient(const Vec& q) const noexcept {
  // theta = atan2(x, z) of the hip: d theta = (z dx - x dz) / (x^2 + z^2).
  const Trig t = trig(q);
  const Vec coeff = points_.row(kLegLinks).transpose();
  const Vec2 h = position(coeff, t);
  const Mat2 J = jacobian(coeff, t);
  return ((h.y() * J.row(0) - h.x() * J.row(1)) / h.squaredNorm()).transpose();
}

template <int N>
typename RobotModel<N>::Mat RobotModel<N>::sine_weights(const Trig& t) const noexcept {
  Mat Sd;
  for (int j = 0; j < N; ++j)
    for (int k = 0; k < N; ++k) Sd(j, k) = D_(j, k) * (t.s[j] * t.c[k] - t.c[j] * t.s[k]);
  return Sd;
}

template <int N>
typename RobotModel<N>::Mat RobotModel<N>::mass_matrix(const Vec& q) const noexcept {
  return mass_matrix_at(trig(q));
}

template <int N>
typename RobotModel<N>::Mat RobotModel<N>::mass_matrix_at(const Trig& t) const noexcept {
  Mat Mphi;
  for (int j = 0; j < N; ++j)
    for (int k = 0; k < N; ++k) Mphi(j, k) = D_(j, k) * (t.c[j] * t.c[k] + t.s[j] * t.s[k]);
  Mphi.diagonal() += I_;
  Mat M = A_.transpose() * Mphi * A_;
  M.diagonal() += rotor_;
  return M;
}

template <int N>
typename RobotModel<N>::Mat RobotModel<N>::coriolis_matrix(const Vec& q, const Vec& dq) const noexcept {
  return A_.transpose() * sine_weights(trig(q)) * (A_ * dq).asDiagonal() * A_;
}

template <int N>
typename RobotModel<N>::Vec RobotModel<N>::coriolis_vector(const Vec& q, const Vec& dq) const noexcept {
  return A_.transpose() * (sine_weights(trig(q)) * (A_ * dq).cwiseAbs2());
}

template <int N>
typename RobotModel<N>::Vec RobotModel<N>::gravity_vector(const Vec& q) const noexcept {
  return A_.transpose() * (-gravity_ * b_.cwiseProduct(trig(q).s));
}

template <int N>
double RobotModel<N>::kinetic_energy(const Vec& q, const Vec& dq) const noexcept {
  return 0.5 * dq.dot(mass_matrix(q) * dq);
}

template <int N>
double RobotModel<N>::potential_energy(const Vec& q) const noexcept {
  return gravity_ * b_.dot(trig(q).c);
}

template <int N>
double RobotModel<N>::angular_momentum(const Vec& q, const Vec& dq) const noexcept {
  return mass_matrix(q).row(N - 1).dot(dq);
}

template <int N>
Vec2 RobotModel<N>::stance_force(const Vec& q, const Vec& dq, const Vec& ddq) const noexcept {
  // m c = sum_k b_k (sin, cos)(phi_k): m c'' = sum_k b_k [phi_k'' (cos, -sin) - phi_k'^2 (sin, cos)]
  const Trig t = trig(q);
  const Vec w1 = (A_ * ddq).cwiseProduct(b_), w2 = (A_ * dq).cwiseAbs2().cwiseProduct(b_);
  return Vec2(w1.dot(t.c) - w2.dot(t.s), -w1.dot(t.s) - w2.dot(t.c) + total_mass_ * gravity_);
}

template <int N>
Status RobotModel<N>::forward_dynamics(const Vec& q, const Vec& dq, const VecU& u, Vec& ddq) const noexcept {
  Ldlt<N> f;
  if (!ldlt(mass_matrix(q), f)) return Status::kNotPositiveDefinite;
  Vec rhs = -(coriolis_vector(q, dq) + gravity_vector(q));
  rhs.template head<N - 1>() += u;
  ddq = ldlt_solve(f, rhs);
  return ddq.allFinite() ? Status::kOk : Status::kNotFinite;
}

template <int N>
void RobotModel<N>::mass_matrix_partials(const Vec& q, std::array<Mat, N - 1>& dM) const noexcept {
  // dM_phi_jk/dq_i = -Sd_jk (A_ji - A_ki), then the congruence with A.
  const Mat Sd = sine_weights(trig(q));
  for (int i = 0; i < N - 1; ++i) {
    Mat dMphi;
    for (int j = 0; j < N; ++j)
      for (int k = 0; k < N; ++k) dMphi(j, k) = -Sd(j, k) * (A_(j, i) - A_(k, i));
    dM[i] = A_.transpose() * dMphi * A_;
  }
}

template <int N>
void RobotModel<N>::partials_and_gyroscopic(const Mat& Sd, const Mat& T, const Vec& p, std::array<Mat, N - 1>& X,
                                            Mat& S) const noexcept {
  // d(M^-1) = dT T' + T dT' = -M^-1 dM M^-1, so X = T^-1 dT (lower triangular) has
  // X + X' = W = -T' dM T: X is W's strict lower triangle plus half its diagonal. S = J T - (J T)'
  // with column i of J = dT_i' p0 = X_i' p, p0 = T^-T p (docs/model.md, "Port-Hamiltonian form").
  // dM_phi_jk/dq_i = -Sd_jk (A_ji - A_ki).
  Eigen::Matrix<double, N, N - 1> J;  // no column for q_N: T does not depend on it
  for (int i = 0; i < N - 1; ++i) {
    Mat dMphi;
    for (int j = 0; j < N; ++j)
      for (int k = 0; k < N; ++k) dMphi(j, k) = -Sd(j, k) * (A_(j, i) - A_(k, i));
    const Mat W = -T.transpose() * (A_.transpose() * dMphi * A_) * T;
    X[i] = W.template triangularView<Eigen::StrictlyLower>();
    X[i].diagonal() = 0.5 * W.diagonal();
    J.col(i) = X[i].transpose() * p;
  }
  S = skew_product<N>(J, T);
}

template <int N>
Status RobotModel<N>::ph_form(const Vec& q, const Vec& p, PhForm& f) const noexcept {
  const Trig t = trig(q);
  const Status s = inverse_cholesky_factor(mass_matrix_at(t), f.T);
  if (s != Status::kOk) return s;
  f.grad_V = gravity_vector(q);
  std::array<Mat, N - 1> X;
  partials_and_gyroscopic(sine_weights(t), f.T, p, X, f.S);
  for (int i = 0; i < N - 1; ++i) f.dT[i] = f.T * X[i];
  return f.S.allFinite() ? Status::kOk : Status::kNotFinite;
}

template <int N>
Status RobotModel<N>::ph_rate_at(const RobotModel& model, const BasicModelTerms<N>& m, const Vec& dq,
                                 BasicPhRate<N>& f, Vec& p) noexcept {
  f.grad_V = m.gravity;
  const Status s = inverse_cholesky_factor(m.M, f.T, &f.T_inv);
  if (s != Status::kOk) return s;
  p = lower_times(f.T_inv, dq);
  // The factors of S and dT/dt (docs/model.md): with B = A T and R = Sd B (rows b_j, r_j),
  // X_i + X_i' = W_i = sum_j A_ji P_j, P_j = b_j r_j' + r_j b_j', X_i the lower half of W_i. So
  //   sum_i X_i dq_i is the lower half of sum_j w_j P_j, w = sum_i A(:, i) dq_i (joints i),
  //   column i of J = X_i' p = sum_j A_ji Q_j, Q_j(b) = r_j(b) beta_j(b) + b_j(b) (rho_j(b) - r_j(b) p_b),
  // beta_j and rho_j the suffix sums of b_j o p and r_j o p.
  const auto Aj = model.A_.template leftCols<N - 1>();
  const Mat B = model.A_ * f.T;
  const Mat R = m.Sd * B;
  f.b = B;
  f.r = R;
  f.w = Aj * dq.template head<N - 1>();
  Mat Q;  // column j: Q_j
  for (int j = 0; j < N; ++j) {
    double beta = 0.0, rho = 0.0;
    for (int b = N - 1; b >= 0; --b) {
      const double rb = R(j, b) * p[b];
      beta += B(j, b) * p[b];
      rho += rb;
      Q(b, j) = R(j, b) * beta + B(j, b) * (rho - rb);
    }
  }
  f.J = Q * Aj;
  return f.J.allFinite() && f.b.allFinite() && f.r.allFinite() && f.w.allFinite() ? Status::kOk : Status::kNotFinite;
}

template <int N>
BasicModelTerms<N> RobotModel<N>::terms(const Vec& q, const Vec& dq, unsigned need) const noexcept {
  BasicModelTerms<N> m;
  m.trig = trig(q);
  const Trig& t = m.trig;
  if (need & TermNeeds::kTheta) {
    // theta = atan2(x, z) of the hip h = sum_p c_p (sin, cos)(phi_p); along dq, with w = A dq:
    // x' = sum c cos(phi) w, z' = -sum c sin(phi) w, x'' = -sum c sin(phi) w^2, z'' = -sum c cos(phi) w^2.
    const Vec c = points_.row(kLegLinks).transpose();
    const Vec w = A_ * dq;
    const double x = c.dot(t.s), z = c.dot(t.c), r2 = x * x + z * z;
    const Mat2 J = jacobian(c, t);
    m.theta = math::atan2(x, z);
    m.theta_grad = ((z * J.row(0) - x * J.row(1)) / r2).transpose();
    m.dtheta = m.theta_grad.dot(dq);
    const double dx = J.row(0).dot(dq), dz = J.row(1).dot(dq);
    const Vec cw2 = c.cwiseProduct(w.cwiseAbs2());
    const double ddx = -cw2.dot(t.s), ddz = -cw2.dot(t.c);
    m.theta_curvature = (z * ddx - x * ddz) / r2 - 2.0 * (z * dx - x * dz) * (x * dx + z * dz) / (r2 * r2);
  }
  // The sine weights only for the terms built from them (theta alone needs none).
  const Mat Sd = need & (TermNeeds::kBias | TermNeeds::kMassRate | TermNeeds::kSineWeights) ? sine_weights(t) : Mat();
  if (need & TermNeeds::kBias) m.bias = A_.transpose() * (Sd * (A_ * dq).cwiseAbs2() - gravity_ * b_.cwiseProduct(t.s));
  if (need & TermNeeds::kMass) m.M = mass_matrix_at(t);
  if ((need & TermNeeds::kMassFactor) == TermNeeds::kMassFactor) m.mass_factored = ldlt(m.M, m.mass_factor);
  if (need & TermNeeds::kMassRate) {
    const Vec w = A_ * dq;
    Mat dMphi;
    for (int j = 0; j < N; ++j)
      for (int k = 0; k < N; ++k) dMphi(j, k) = -Sd(j, k) * (w[j] - w[k]);
    m.dM = A_.transpose() * dMphi * A_;
  }
  if (need & TermNeeds::kSineWeights) m.Sd = Sd;
  if (need & TermNeeds::kGravity) m.gravity = A_.transpose() * (-gravity_ * b_.cwiseProduct(t.s));
  return m;
}

template <int N>
Status RobotModel<N>::momenta(const Vec& q, const Vec& dq, Vec& p) const noexcept {
  Mat T;
  const Status s = inverse_cholesky_factor(mass_matrix(q), T);
  if (s == Status::kOk) p = T.template triangularView<Eigen::Lower>().solve(dq);
  return s;
}

template <int N>
Status RobotModel<N>::ph_dynamics(const Vec& q, const Vec& p, const VecU& u, Vec& dq, Vec& dp) const noexcept {
  PhForm f;
  const Status s = ph_form(q, p, f);
  if (s != Status::kOk) return s;
  dq = f.T * p;
  dp = -f.T.transpose() * f.grad_V + f.S * p;
  dp.template head<N - 1>() += f.T.template topLeftCorner<N - 1, N - 1>().transpose() * u;
  return dq.allFinite() && dp.allFinite() ? Status::kOk : Status::kNotFinite;
}

template <int N>
typename RobotModel<N>::Vec RobotModel<N>::relabel(const Vec& q) noexcept {
  Vec r = q;
  for (int e = 0; e < kLegLinks; ++e) std::swap(r[2 * e], r[2 * e + 1]);
  return r;
}

template <int N>
Status RobotModel<N>::impact(const Vec& q, const Vec& dq, Impact& r) const noexcept {
  // As Model::impact: extended coordinates (q, p0), p0 the stance-foot position, the striking
  // foot at p0 + f(q). Me (dqe+ - dqe-) = E' F and E dqe+ = 0, E = [J_foot, I2], solved together.
  constexpr int K = N + 4;
  using MatK = Eigen::Matrix<double, K, K>;
  using VecK = Eigen::Matrix<double, K, 1>;
  const Trig t = trig(q);
  const Mat2 mJc = jacobian(b_, t);  // m_total * CoM Jacobian
  const Mat2 Jf = jacobian(points_.row(kPoints - 1).transpose(), t);
  const Mat M = mass_matrix(q);

  MatK A = MatK::Zero();
  A.template topLeftCorner<N, N>() = M;
  A.template block<N, 2>(0, N) = mJc.transpose();
  A.template block<2, N>(N, 0) = mJc;
  A.template block<2, 2>(N, N) = total_mass_ * Eigen::Matrix2d::Identity();
  A.template block<N, 2>(0, N + 2) = -Jf.transpose();
  A.template block<2, 2>(N, N + 2) = -Eigen::Matrix2d::Identity();
  A.template block<2, N>(N + 2, 0) = Jf;
  A.template block<2, 2>(N + 2, N) = Eigen::Matrix2d::Identity();

  VecK rhs = VecK::Zero();
  rhs.template head<N>() = M * dq;  // pre-impact: stance foot at rest
  rhs.template segment<2>(N) = mJc * dq;
  const VecK x = A.partialPivLu().solve(rhs);

  r.q_plus = relabel(q);
  r.dq_plus = relabel(x.template head<N>());
  r.liftoff_velocity = x.template segment<2>(N);
  r.impulse = x.template segment<2>(N + 2);
  return x.allFinite() ? Status::kOk : Status::kNotFinite;
}

template class RobotModel<3>;
template class RobotModel<5>;
template class RobotModel<7>;

}  // namespace bipedpbc
