// The walking controllers: the closed-loop identities of IDA-PBC (eq. 13, 18, 21, 22), of the
// passivity-based HZD controller of [6] (V, dV/dt = -dy' Kd dy, the reduced dynamics) and of IO
// linearization (ddy = -Kp y - Kd dy), all with the nominal model and continuous control, and the
// validation of gains and gait at construction.
//
// Time derivatives "along the flow" integrate the continuous closed loop (controller torque ->
// plant forward dynamics) by +-h, +-2h with one classical RK4 step each and apply the 4th-order
// central difference. The law's terms are rebuilt here from the pH form, the mass matrix and
// h_d, with the ACTUAL theta acceleration of the plant under the computed torque (no lag).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "test_util.hpp"

namespace bipedpbc {
namespace {

using test::Random;
using X = VecX;
using Vec8 = Eigen::Matrix<double, 2 * kActuated, 1>;  // (w1, w2)

using test::gait;
using test::model;
using test::off_orbit;

MatU spd(std::uint32_t seed, double lo, double hi) {
  Random rng(seed);
  return test::random_spd<kActuated>(rng, lo, hi);
}
const MatU kR1General = spd(3, 150.0, 320.0);
const MatU kR2General = spd(4, 180.0, 260.0);
const MatU kKpPbc = 400.0 * MatU::Identity(), kKdPbc = 40.0 * MatU::Identity();
const MatU kKpIol = 1e4 * MatU::Identity(), kKdIol = 200.0 * MatU::Identity();

X join(const VecQ& q, const VecQ& dq) {
  X x;
  x << q, dq;
  return x;
}
VecQ Q(const X& x) { return x.head<kDof>(); }
VecQ Dq(const X& x) { return x.tail<kDof>(); }

// The controller's output at x; a failure fails the test.
ControlOutput control(const Controller& c, const X& x) {
  ControlOutput out;
  EXPECT_EQ(c.compute(Q(x), Dq(x), out), Status::kOk);
  return out;
}

// The continuous closed loop with the nominal plant.
struct Flow {
  const Controller& c;
  const Model& plant = model();
  X f(const X& x) const {
    const VecU u = control(c, x).u;
    VecQ ddq;
    EXPECT_EQ(plant.forward_dynamics(Q(x), Dq(x), u, ddq), Status::kOk);
    return join(Dq(x), ddq);
  }
  X rk4(const X& x, double h) const {
    const X k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  /// d/dt fun(x(t)) at t = 0; fun returns a double or a fixed-size Eigen object.
  template <class F>
  auto rate(F&& fun, const X& x, double h = 2e-5) const {
    const auto a = fun(rk4(x, 2 * h)), b = fun(rk4(x, h)), c2 = fun(rk4(x, -h)), d = fun(rk4(x, -2 * h));
    using R = std::decay_t<decltype(a)>;
    const R r = (-a + 8 * b - 8 * c2 + d) / (12 * h);
    return r;
  }
};

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }
template <class A, class B>
double rel(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return (a - b).norm() / b.norm();
}

// States where the identities are checked: samples of the first step of a continuous-control run
// from the off-orbit start while the Lyapunov value is above `cutoff` (well above integration
// noise), plus seeded perturbations of the orbit over the whole step.
std::vector<X> sample_states(const Controller& c, std::uint32_t seed, double cutoff) {
  SimulationOptions opt;
  opt.control_period = 0.0;
  opt.steps = 1;
  opt.rtol = opt.atol = 1e-10;
  Simulator sim(model(), c, opt);
  const auto [q0, dq0] = off_orbit();
  sim.reset(q0, dq0);
  EXPECT_EQ(sim.run(), Outcome::kCompleted) << sim.reason();
  std::vector<X> out;
  const Trajectory& tr = sim.trajectory();
  for (size_t i = 0; i < tr.t.size(); i += 3)
    if (tr.step[i] == 0 && tr.lyapunov[i] > cutoff) out.push_back(join(tr.q[i], tr.dq[i]));
  EXPECT_GE(out.size(), 7u);
  const ZeroDynamics zd(model(), gait());
  Random rng(seed);
  for (int k = 0; k < 8; ++k) {
    const double th = gait().theta_plus + 0.02 + k * (gait().theta_minus - gait().theta_plus - 0.04) / 7;
    const GaitSample s = zd.sample_at(th);
    VecQ q = s.q, dq = s.dq + rng.vec_q(-0.5, 0.5);
    q.head<kActuated>() += rng.vec_u(-0.05, 0.05);
    q[kUnactuated] += rng.uniform(-0.02, 0.02);
    out.push_back(join(q, dq));
  }
  return out;
}

struct ThetaTerms {
  double theta, dtheta, curvature;
  VecQ grad;
  VecU hd, dhd, ddhd;
};
ThetaTerms theta_terms(const VecQ& q, const VecQ& dq) {
  ThetaTerms t;
  t.theta = model().theta(q);
  t.grad = model().theta_gradient(q);
  t.dtheta = t.grad.dot(dq);
  t.curvature = model().theta_curvature(q, dq);
  gait().desired(t.theta, t.hd, t.dhd, t.ddhd);
  return t;
}

// ---------------------------------------------------------------------------- IDA-PBC

class IdaPbcIdentities : public ::testing::TestWithParam<bool> {
 protected:
  IdaPbc make() const {
    return GetParam() ? IdaPbc(model(), gait(), kR1General, kR2General) : test::default_ida_pbc();
  }
};
INSTANTIATE_TEST_SUITE_P(Gains, IdaPbcIdentities, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "General" : "Default"; });

TEST_P(IdaPbcIdentities, LyapunovRateAlongTheFlowIsMinusWeightedNorms) {
  const IdaPbc c = make();
  const Flow flow{c};
  ControlOutput out;
  for (const X& x : sample_states(c, 11, 1e-6)) {
    ASSERT_EQ(c.compute(Q(x), Dq(x), out), Status::kOk);
    const VecU w1 = out.q_tilde, w2 = out.w2;
    const double H = out.lyapunov, rate = out.lyapunov_rate;
    EXPECT_NEAR(H, 0.5 * (w1.squaredNorm() + w2.squaredNorm()), 1e-12 * H);
    const double expected = -w1.dot(c.R1() * w1) - w2.dot(c.R2() * w2);
    EXPECT_NEAR(rate, expected, 1e-12 * std::abs(expected));
    EXPECT_LT(rate, 0.0);
    const double measured = flow.rate([&](const X& z) { return control(c, z).lyapunov; }, x);
    EXPECT_LT(rel(measured, rate), 1e-6) << "dH_d/dt " << measured << " vs " << rate << " at H_d = " << H;
  }
}

TEST_P(IdaPbcIdentities, ClosedLoopIsEq22) {
  const IdaPbc c = make();
  const Flow flow{c};
  ControlOutput out;
  for (const X& x : sample_states(c, 12, 1e-6)) {
    ASSERT_EQ(c.compute(Q(x), Dq(x), out), Status::kOk);
    Vec8 w;
    w << out.q_tilde, out.w2;
    PhForm f;
    VecQ p;
    ASSERT_EQ(ph_form_from_velocity(model(), Q(x), Dq(x), f, p), Status::kOk);
    const MatU Taa = f.T.topLeftCorner<kActuated, kActuated>(), Saa = f.S.topLeftCorner<kActuated, kActuated>();
    Eigen::Matrix<double, 2 * kActuated, 2 * kActuated> J;
    J << -c.R1(), Taa, -Taa.transpose(), Saa - c.R2();
    const Vec8 expected = J * w;
    const Vec8 measured = flow.rate(
        [&](const X& z) {
          const ControlOutput oz = control(c, z);
          Vec8 wz;
          wz << oz.q_tilde, oz.w2;
          return wz;
        },
        x);
    EXPECT_LT(rel(measured, expected), 1e-6) << "measured " << measured.transpose() << "\n(22)     "
                                             << expected.transpose();
  }
}

TEST_P(IdaPbcIdentities, ErrorVariablesVcEq18AndTorque) {
  constexpr int na = kActuated, iu = kUnactuated;
  const IdaPbc c = make();
  ControlOutput out;
  for (const X& x : sample_states(c, 13, 1e-6)) {
    const VecQ q = Q(x), dq = Dq(x);
    ASSERT_EQ(c.compute(q, dq, out), Status::kOk);
    PhForm f;
    VecQ p;
    ASSERT_EQ(ph_form_from_velocity(model(), q, dq, f, p), Status::kOk);
    const MatU Taa = f.T.topLeftCorner<na, na>();
    const ThetaTerms t = theta_terms(q, dq);
    // w1 = q~, w2 = T_aa^-1 R1 q~ + p~, p~ = p_a - T_aa^-1 dq_d.
    const VecU qt = q.head<na>() - t.hd;
    const VecU pt = p.head<na>() - Taa.lu().solve(VecU(t.dhd * t.dtheta));
    EXPECT_LT(test::error(out.q_tilde, qt), 1e-12);
    EXPECT_LT(test::error(out.p_tilde, pt), 1e-10);
    EXPECT_LT(test::error(out.w2, VecU(Taa.lu().solve(VecU(c.R1() * qt)) + pt)), 1e-9);
    // (18): v_c = T_au dV/dq5 - S_au p5, with T_au the row T[4, 0:4] and S_au the column S[0:4, 4].
    const VecU vc = f.T.block<1, na>(iu, 0).transpose() * f.grad_V[iu] - f.S.block<na, 1>(0, iu) * p[iu];
    EXPECT_LT(test::error(out.v_c, vc), 1e-10);
    // u = T_aa^-T (v_c + v_t).
    EXPECT_LT(test::error(out.u, VecU(Taa.transpose().lu().solve(VecU(out.v_c + out.v_t)))), 1e-9);
  }
}

// v_t of eq. (21), rebuilt with the theta acceleration implied by ddq.
VecU eq21(const IdaPbc& c, const VecQ& q, const VecQ& dq, const VecQ& ddq) {
  constexpr int na = kActuated;
  PhForm f;
  VecQ p;
  EXPECT_EQ(ph_form_from_velocity(model(), q, dq, f, p), Status::kOk);
  const MatU Taa = f.T.topLeftCorner<na, na>(), Saa = f.S.topLeftCorner<na, na>();
  const MatU Ti = Taa.inverse();
  const ThetaTerms t = theta_terms(q, dq);
  const double ddtheta = t.grad.dot(ddq) + t.curvature;
  const VecU qt = q.head<na>() - t.hd;
  const VecU dqd = t.dhd * t.dtheta;
  const VecU ddqd = t.ddhd * t.dtheta * t.dtheta + t.dhd * ddtheta;
  const VecU pd = Ti * dqd, pt = p.head<na>() - pd;
  MatU dTaa = MatU::Zero();
  for (int i = 0; i < na; ++i) dTaa += f.dT[i].topLeftCorner<na, na>() * dq[i];
  const MatU dTi = -Ti * dTaa * Ti;
  const VecU dpd = dTi * dqd + Ti * ddqd;
  const MatU& R1 = c.R1();
  const MatU& R2 = c.R2();
  return -dTi * R1 * qt + dpd - Saa * pd - Taa.transpose() * (qt - f.grad_V.head<na>()) +
         (Saa - R2) * Ti * R1 * qt - Ti * R1 * Taa * pt - R2 * pt;
}

TEST_P(IdaPbcIdentities, ImplicitThetaAccelerationSolvedExactly) {
  const IdaPbc c = make();
  ControlOutput out;
  for (const X& x : sample_states(c, 14, 1e-6)) {
    const VecQ q = Q(x), dq = Dq(x);
    ASSERT_EQ(c.compute(q, dq, out), Status::kOk);
    VecQ ddq, ddq0;
    ASSERT_EQ(model().forward_dynamics(q, dq, out.u, ddq), Status::kOk);
    const VecU vt = eq21(c, q, dq, ddq);
    const double scale = std::max(1.0, vt.cwiseAbs().maxCoeff());
    EXPECT_LT((out.v_t - vt).cwiseAbs().maxCoeff(), 1e-9 * scale);
    MatQ T;
    ASSERT_EQ(cholesky_factor(model(), q, T), Status::kOk);
    const MatU Taa = T.topLeftCorner<kActuated, kActuated>();
    EXPECT_LT((Taa.transpose() * out.u - out.v_c - vt).cwiseAbs().maxCoeff(), 1e-9 * scale);
    // The check can tell: with the zero-torque theta acceleration (a lagged/explicit law) it fails.
    ASSERT_EQ(model().forward_dynamics(q, dq, VecU::Zero(), ddq0), Status::kOk);
    EXPECT_GT((eq21(c, q, dq, ddq0) - out.v_t).cwiseAbs().maxCoeff(), 1e-4 * scale);
  }
}

TEST(IdaPbc, UsesItsOwnModel) {
  // A controller built on a wrong model (torso 30% heavier, femur inertia -20%) obeys eq. (13)
  // on a plant equal to ITS model, and not on the true robot: compute() uses the controller's
  // model throughout, including the implicit theta acceleration.
  Parameters p = gait().parameters;
  p.torso.mass *= 1.3;
  p.femur.inertia *= 0.8;
  const Model wrong(p);
  const IdaPbc c = test::default_ida_pbc(wrong);
  const Flow own{c, wrong}, truth{c, model()};
  const auto H = [&](const X& z) { return control(c, z).lyapunov; };
  const ZeroDynamics zd(model(), gait());
  Random rng(41);
  double worst_truth = 0;
  for (int k = 0; k < 5; ++k) {
    const GaitSample s = zd.sample_at(gait().theta_plus + 0.1 * (k + 1));
    VecQ q = s.q;
    q.head<kActuated>() += rng.vec_u(-0.05, 0.05);
    const X x = join(q, s.dq + rng.vec_q(-0.5, 0.5));
    ControlOutput out;
    ASSERT_EQ(c.compute(Q(x), Dq(x), out), Status::kOk);
    const double rate = out.lyapunov_rate;
    EXPECT_LT(rel(own.rate(H, x), rate), 1e-6);
    worst_truth = std::max(worst_truth, rel(truth.rate(H, x), rate));
  }
  EXPECT_GT(worst_truth, 1e-3);
}

// ------------------------------------------------------------------- [6]: passivity-based HZD

struct Reduced {
  MatU Mbar;
  VecU Nbar;
};
Reduced reduced(const VecQ& q, const VecQ& dq) {
  const MatQ M = model().mass_matrix(q);
  const VecQ N = model().coriolis_matrix(q, dq) * dq + model().gravity_vector(q);
  constexpr int na = kActuated, iu = kUnactuated;
  const VecU Mau = M.block<na, 1>(0, iu);
  return {M.topLeftCorner<na, na>() - Mau * Mau.transpose() / M(iu, iu), N.head<na>() - Mau * N[iu] / M(iu, iu)};
}

TEST(PassivityHzd, LyapunovIsRecomputedVAndItsRateIsMinusDampingPower) {
  const PassivityHzd c(model(), gait(), kKpPbc, kKdPbc);
  const Flow flow{c};
  ControlOutput out;
  for (const X& x : sample_states(c, 21, 1e-6)) {
    const VecQ q = Q(x), dq = Dq(x);
    ASSERT_EQ(c.compute(q, dq, out), Status::kOk);
    const ThetaTerms t = theta_terms(q, dq);
    const VecU y = q.head<kActuated>() - t.hd, dy = dq.head<kActuated>() - t.dhd * t.dtheta;
    EXPECT_LT(test::error(out.y, y), 1e-12);
    EXPECT_LT(test::error(out.dy, dy), 1e-10);
    const MatU Mbar = reduced(q, dq).Mbar;
    const double V = 0.5 * dy.dot(Mbar * dy) + 0.5 * y.dot(kKpPbc * y);
    EXPECT_NEAR(out.lyapunov, V, 1e-10 * V);
    const double rate = -dy.dot(kKdPbc * dy);
    EXPECT_NEAR(out.lyapunov_rate, rate, 1e-9 * std::abs(rate));
    const double measured = flow.rate([&](const X& z) { return control(c, z).lyapunov; }, x);
    EXPECT_LT(rel(measured, rate), 1e-6) << "dV/dt " << measured << " vs " << rate;
  }
}

TEST(PassivityHzd, ReducedDynamicsAndLawWithActualThetaAcceleration) {
  const PassivityHzd c(model(), gait(), kKpPbc, kKdPbc);
  const Flow flow{c};
  ControlOutput out;
  for (const X& x : sample_states(c, 22, 1e-6)) {
    const VecQ q = Q(x), dq = Dq(x);
    ASSERT_EQ(c.compute(q, dq, out), Status::kOk);
    const VecU& u = out.u;
    VecQ ddq;
    ASSERT_EQ(model().forward_dynamics(q, dq, u, ddq), Status::kOk);
    const ThetaTerms t = theta_terms(q, dq);
    const double ddtheta = t.grad.dot(ddq) + t.curvature;
    const VecU y = q.head<kActuated>() - t.hd, dy = dq.head<kActuated>() - t.dhd * t.dtheta;
    const VecU hdd = t.ddhd * t.dtheta * t.dtheta + t.dhd * ddtheta;
    const VecU ddy = ddq.head<kActuated>() - hdd;
    const Reduced r = reduced(q, dq);
    const MatU L = 0.5 * flow.rate([&](const X& z) { return reduced(Q(z), Dq(z)).Mbar; }, x);
    const VecU a = r.Mbar * ddy, b = (L + kKdPbc) * dy, k = kKpPbc * y;
    const double scale = std::max({a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff(), k.cwiseAbs().maxCoeff()});
    EXPECT_LT((a + b + k).cwiseAbs().maxCoeff(), 1e-7 * scale) << (a + b + k).transpose();
    const VecU law = r.Mbar * hdd - (k + b) + r.Nbar;
    EXPECT_LT((u - law).cwiseAbs().maxCoeff(), 1e-7 * std::max(1.0, u.cwiseAbs().maxCoeff()));
  }
}

// ---------------------------------------------------------------------- IO linearization

TEST(IoLinearization, OutputDynamicsAreExactlyTheLinearPd) {
  const IoLinearization c(model(), gait(), kKpIol, kKdIol);
  ControlOutput out;
  for (const X& x : sample_states(c, 31, 1e-8)) {
    const VecQ q = Q(x), dq = Dq(x);
    ASSERT_EQ(c.compute(q, dq, out), Status::kOk);
    VecQ ddq;
    ASSERT_EQ(model().forward_dynamics(q, dq, out.u, ddq), Status::kOk);
    const ThetaTerms t = theta_terms(q, dq);
    const double ddtheta = t.grad.dot(ddq) + t.curvature;
    const VecU y = q.head<kActuated>() - t.hd, dy = dq.head<kActuated>() - t.dhd * t.dtheta;
    const VecU ddy = ddq.head<kActuated>() - t.ddhd * t.dtheta * t.dtheta - t.dhd * ddtheta;
    const VecU target = -kKpIol * y - kKdIol * dy;
    EXPECT_LT((ddy - target).cwiseAbs().maxCoeff(), 1e-8 * std::max(1.0, target.cwiseAbs().maxCoeff()));
    // The law's y is q_a - h_d with h_d from its own polynomial: equal to ours to the rounding of
    // q_a and h_d (absolute, since y is their small difference), and its value is |y|^2.
    EXPECT_LT((out.y - y).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_NEAR(out.lyapunov, out.y.squaredNorm(), 1e-15 * out.y.squaredNorm());
  }
}

TEST(Controllers, NonFiniteStateIsAStatusNotAnException) {
  const IdaPbc a = test::default_ida_pbc();
  const PassivityHzd b(model(), gait(), kKpPbc, kKdPbc);
  const IoLinearization c(model(), gait(), kKpIol, kKdIol);
  VecQ q = off_orbit().q, dq = off_orbit().dq;
  q[2] = std::nan("");
  ControlOutput out;
  for (const Controller* ctl : {static_cast<const Controller*>(&a), static_cast<const Controller*>(&b),
                                static_cast<const Controller*>(&c)}) {
    EXPECT_EQ(ctl->compute(q, dq, out), Status::kNotFinite) << ctl->name();
    EXPECT_EQ(ctl->compute(off_orbit().q, dq * std::numeric_limits<double>::infinity(), out), Status::kNotFinite)
        << ctl->name();
  }
  EXPECT_STREQ(a.name(), "ida-pbc");
  EXPECT_STREQ(b.name(), "pbc");
  EXPECT_STREQ(c.name(), "io-lin");
}

// ------------------------------------------------------------------------------------- gains

enum class Kind { kIda, kPbc, kIol };
const char* const kNames[3][2] = {{"R1", "R2"}, {"Kp", "Kd"}, {"Kp", "Kd"}};

void construct(Kind kind, const MatU& a, const MatU& b, const Gait& g = gait()) {
  switch (kind) {
    case Kind::kIda: IdaPbc(model(), g, a, b); break;
    case Kind::kPbc: PassivityHzd(model(), g, a, b); break;
    case Kind::kIol: IoLinearization(model(), g, a, b); break;
  }
}

TEST(Gains, BadGainsThrowErrorNamingTheGain) {
  const MatU good = 200.0 * MatU::Identity();
  MatU nonsym = good;
  nonsym(0, 3) += 1.0;
  const MatU indefinite = VecU(200.0, 100.0, -1.0, 50.0).asDiagonal();
  MatU nan = good, inf = good;
  nan(1, 1) = std::nan("");
  inf(2, 2) = std::numeric_limits<double>::infinity();
  const std::pair<const char*, MatU> bad[] = {{"non-symmetric", nonsym}, {"indefinite", indefinite},
                                             {"zero", MatU::Zero()},   {"negative", -good},
                                             {"NaN", nan},             {"Inf", inf}};
  for (Kind kind : {Kind::kIda, Kind::kPbc, Kind::kIol}) {
    for (int which = 0; which < 2; ++which) {
      const char* name = kNames[static_cast<int>(kind)][which];
      const char* other = kNames[static_cast<int>(kind)][1 - which];
      for (const auto& [what, K] : bad) {
        try {
          construct(kind, which == 0 ? K : good, which == 0 ? good : K);
          ADD_FAILURE() << what << " " << name << " accepted";
        } catch (const Error& e) {
          const std::string msg = e.what();
          EXPECT_NE(msg.find(std::string("gain ") + name), std::string::npos) << what << ": " << msg;
          EXPECT_EQ(msg.find(other), std::string::npos) << what << ": " << msg;
        }
      }
    }
  }
}

TEST(Gains, CheckGainAcceptsSpdAndNamesWhat) {
  EXPECT_NO_THROW(check_gain(kR1General, "R1"));
  EXPECT_NO_THROW(check_gain(1e-3 * MatU::Identity(), "Kd"));
  try {
    check_gain(-MatU::Identity(), "my gain");
    ADD_FAILURE() << "negative definite accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("my gain"), std::string::npos) << e.what();
  }
}

TEST(Gains, GaitWithThetaMinusNotAboveThetaPlusRejected) {
  for (double shift : {0.0, -0.05}) {
    Gait g = gait();
    g.theta_minus = g.theta_plus + shift;
    for (Kind kind : {Kind::kIda, Kind::kPbc, Kind::kIol}) {
      try {
        construct(kind, 200.0 * MatU::Identity(), 200.0 * MatU::Identity(), g);
        ADD_FAILURE() << "gait with theta- = theta+ + " << shift << " accepted";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("theta"), std::string::npos) << e.what();
      }
    }
  }
}

// Compile-time: the control step cannot throw.
static_assert(noexcept(std::declval<const IdaPbc&>().compute(
    std::declval<const VecQ&>(), std::declval<const VecQ&>(), std::declval<ControlOutput&>())));
static_assert(noexcept(std::declval<const PassivityHzd&>().compute(
    std::declval<const VecQ&>(), std::declval<const VecQ&>(), std::declval<ControlOutput&>())));
static_assert(noexcept(std::declval<const IoLinearization&>().compute(
    std::declval<const VecQ&>(), std::declval<const VecQ&>(), std::declval<ControlOutput&>())));
static_assert(noexcept(std::declval<const Controller&>().compute(
    std::declval<const VecQ&>(), std::declval<const VecQ&>(), std::declval<ControlOutput&>())));
static_assert(noexcept(std::declval<Simulator&>().advance_to(1.0)));
static_assert(noexcept(std::declval<Simulator&>().run()));

}  // namespace
}  // namespace bipedpbc
