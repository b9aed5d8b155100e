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
using X = Eigen::Matrix<double, 10, 1>;
using Vec8 = Eigen::Matrix<double, 8, 1>;

using test::gait;
using test::model;
using test::off_orbit;

Mat4 spd(std::uint32_t seed, double lo, double hi) {
  Random rng(seed);
  Mat4 A;
  for (int i = 0; i < 4; ++i) A.col(i) = rng.vec4(-1, 1);
  const Eigen::HouseholderQR<Mat4> qr(A);
  const Mat4 Q = qr.householderQ();
  const Vec4 ev = Vec4::LinSpaced(lo, hi);
  return Q * ev.asDiagonal() * Q.transpose();
}
const Mat4 kR1General = spd(3, 150.0, 320.0);
const Mat4 kR2General = spd(4, 180.0, 260.0);
const Mat4 kKpPbc = 400.0 * Mat4::Identity(), kKdPbc = 40.0 * Mat4::Identity();
const Mat4 kKpIol = 1e4 * Mat4::Identity(), kKdIol = 200.0 * Mat4::Identity();

X join(const Vec5& q, const Vec5& dq) {
  X x;
  x << q, dq;
  return x;
}
Vec5 Q(const X& x) { return x.head<5>(); }
Vec5 Dq(const X& x) { return x.tail<5>(); }

// The continuous closed loop with the nominal plant.
struct Flow {
  Controller& c;
  const Model& plant = model();
  X f(const X& x) const {
    Vec4 u;
    EXPECT_EQ(c.compute(Q(x), Dq(x), u), Status::kOk);
    Vec5 ddq;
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
std::vector<X> sample_states(Controller& c, std::uint32_t seed, double cutoff) {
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
    Vec5 q = s.q, dq = s.dq + rng.vec5(-0.5, 0.5);
    q.head<4>() += rng.vec4(-0.05, 0.05);
    q[4] += rng.uniform(-0.02, 0.02);
    out.push_back(join(q, dq));
  }
  return out;
}

struct ThetaTerms {
  double theta, dtheta, curvature;
  Vec5 grad;
  Vec4 hd, dhd, ddhd;
};
ThetaTerms theta_terms(const Vec5& q, const Vec5& dq) {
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
    return GetParam() ? IdaPbc(model(), gait(), kR1General, kR2General) : IdaPbc(model(), gait());
  }
};
INSTANTIATE_TEST_SUITE_P(Gains, IdaPbcIdentities, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "General" : "Default"; });

TEST_P(IdaPbcIdentities, LyapunovRateAlongTheFlowIsMinusWeightedNorms) {
  IdaPbc c = make();
  const Flow flow{c};
  Vec4 u;
  for (const X& x : sample_states(c, 11, 1e-6)) {
    ASSERT_EQ(c.compute(Q(x), Dq(x), u), Status::kOk);
    const Vec4 w1 = c.w1(), w2 = c.w2();
    const double H = c.lyapunov(), rate = c.lyapunov_rate();
    EXPECT_NEAR(H, 0.5 * (w1.squaredNorm() + w2.squaredNorm()), 1e-12 * H);
    const double expected = -w1.dot(c.R1() * w1) - w2.dot(c.R2() * w2);
    EXPECT_NEAR(rate, expected, 1e-12 * std::abs(expected));
    EXPECT_LT(rate, 0.0);
    const double measured = flow.rate(
        [&](const X& z) {
          Vec4 v;
          c.compute(Q(z), Dq(z), v);
          return c.lyapunov();
        },
        x);
    EXPECT_LT(rel(measured, rate), 1e-6) << "dH_d/dt " << measured << " vs " << rate << " at H_d = " << H;
  }
}

TEST_P(IdaPbcIdentities, ClosedLoopIsEq22) {
  IdaPbc c = make();
  const Flow flow{c};
  Vec4 u;
  for (const X& x : sample_states(c, 12, 1e-6)) {
    ASSERT_EQ(c.compute(Q(x), Dq(x), u), Status::kOk);
    Vec8 w;
    w << c.w1(), c.w2();
    const PhForm f = ph_form(model(), Q(x), momenta(model(), Q(x), Dq(x)));
    ASSERT_EQ(f.status, Status::kOk);
    const Mat4 Taa = f.T.topLeftCorner<4, 4>(), Saa = f.S.topLeftCorner<4, 4>();
    Eigen::Matrix<double, 8, 8> J;
    J << -c.R1(), Taa, -Taa.transpose(), Saa - c.R2();
    const Vec8 expected = J * w;
    const Vec8 measured = flow.rate(
        [&](const X& z) {
          Vec4 v;
          c.compute(Q(z), Dq(z), v);
          Vec8 wz;
          wz << c.w1(), c.w2();
          return wz;
        },
        x);
    EXPECT_LT(rel(measured, expected), 1e-6) << "measured " << measured.transpose() << "\n(22)     "
                                             << expected.transpose();
  }
}

TEST_P(IdaPbcIdentities, ErrorVariablesVcEq18AndTorque) {
  IdaPbc c = make();
  Vec4 u;
  for (const X& x : sample_states(c, 13, 1e-6)) {
    const Vec5 q = Q(x), dq = Dq(x);
    ASSERT_EQ(c.compute(q, dq, u), Status::kOk);
    const Vec5 p = momenta(model(), q, dq);
    const PhForm f = ph_form(model(), q, p);
    const Mat4 Taa = f.T.topLeftCorner<4, 4>();
    const ThetaTerms t = theta_terms(q, dq);
    // w1 = q~, w2 = T_aa^-1 R1 q~ + p~, p~ = p_a - T_aa^-1 dq_d.
    const Vec4 qt = q.head<4>() - t.hd;
    const Vec4 pt = p.head<4>() - Taa.lu().solve(Vec4(t.dhd * t.dtheta));
    EXPECT_LT(test::error(c.w1(), qt), 1e-12);
    EXPECT_LT(test::error(c.p_tilde(), pt), 1e-10);
    EXPECT_LT(test::error(c.w2(), Vec4(Taa.lu().solve(Vec4(c.R1() * qt)) + pt)), 1e-9);
    // (18): v_c = T_au dV/dq5 - S_au p5, with T_au the row T[4, 0:4] and S_au the column S[0:4, 4].
    const Vec4 vc = f.T.block<1, 4>(4, 0).transpose() * f.grad_V[4] - f.S.block<4, 1>(0, 4) * p[4];
    EXPECT_LT(test::error(c.v_c(), vc), 1e-10);
    // u = T_aa^-T (v_c + v_t).
    EXPECT_LT(test::error(u, Vec4(Taa.transpose().lu().solve(Vec4(c.v_c() + c.v_t())))), 1e-9);
  }
}

// v_t of eq. (21), rebuilt with the theta acceleration implied by ddq.
Vec4 eq21(const IdaPbc& c, const Vec5& q, const Vec5& dq, const Vec5& ddq) {
  const Vec5 p = momenta(model(), q, dq);
  const PhForm f = ph_form(model(), q, p);
  const Mat4 Taa = f.T.topLeftCorner<4, 4>(), Saa = f.S.topLeftCorner<4, 4>();
  const Mat4 Ti = Taa.inverse();
  const ThetaTerms t = theta_terms(q, dq);
  const double ddtheta = t.grad.dot(ddq) + t.curvature;
  const Vec4 qt = q.head<4>() - t.hd;
  const Vec4 dqd = t.dhd * t.dtheta;
  const Vec4 ddqd = t.ddhd * t.dtheta * t.dtheta + t.dhd * ddtheta;
  const Vec4 pd = Ti * dqd, pt = p.head<4>() - pd;
  Mat4 dTaa = Mat4::Zero();
  for (int i = 0; i < 4; ++i) dTaa += f.dT[i].topLeftCorner<4, 4>() * dq[i];
  const Mat4 dTi = -Ti * dTaa * Ti;
  const Vec4 dpd = dTi * dqd + Ti * ddqd;
  const Mat4& R1 = c.R1();
  const Mat4& R2 = c.R2();
  return -dTi * R1 * qt + dpd - Saa * pd - Taa.transpose() * (qt - f.grad_V.head<4>()) +
         (Saa - R2) * Ti * R1 * qt - Ti * R1 * Taa * pt - R2 * pt;
}

TEST_P(IdaPbcIdentities, ImplicitThetaAccelerationSolvedExactly) {
  IdaPbc c = make();
  Vec4 u;
  for (const X& x : sample_states(c, 14, 1e-6)) {
    const Vec5 q = Q(x), dq = Dq(x);
    ASSERT_EQ(c.compute(q, dq, u), Status::kOk);
    Vec5 ddq, ddq0;
    ASSERT_EQ(model().forward_dynamics(q, dq, u, ddq), Status::kOk);
    const Vec4 vt = eq21(c, q, dq, ddq);
    const double scale = std::max(1.0, vt.cwiseAbs().maxCoeff());
    EXPECT_LT((c.v_t() - vt).cwiseAbs().maxCoeff(), 1e-9 * scale);
    const Mat4 Taa = ph_form(model(), q, momenta(model(), q, dq)).T.topLeftCorner<4, 4>();
    EXPECT_LT((Taa.transpose() * u - c.v_c() - vt).cwiseAbs().maxCoeff(), 1e-9 * scale);
    // The check can tell: with the zero-torque theta acceleration (a lagged/explicit law) it fails.
    ASSERT_EQ(model().forward_dynamics(q, dq, Vec4::Zero(), ddq0), Status::kOk);
    EXPECT_GT((eq21(c, q, dq, ddq0) - c.v_t()).cwiseAbs().maxCoeff(), 1e-4 * scale);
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
  IdaPbc c(wrong, gait());
  const Flow own{c, wrong}, truth{c, model()};
  const auto H = [&](const X& z) {
    Vec4 v;
    c.compute(Q(z), Dq(z), v);
    return c.lyapunov();
  };
  const ZeroDynamics zd(model(), gait());
  Random rng(41);
  double worst_truth = 0;
  for (int k = 0; k < 5; ++k) {
    const GaitSample s = zd.sample_at(gait().theta_plus + 0.1 * (k + 1));
    Vec5 q = s.q;
    q.head<4>() += rng.vec4(-0.05, 0.05);
    const X x = join(q, s.dq + rng.vec5(-0.5, 0.5));
    Vec4 u;
    ASSERT_EQ(c.compute(Q(x), Dq(x), u), Status::kOk);
    const double rate = c.lyapunov_rate();
    EXPECT_LT(rel(own.rate(H, x), rate), 1e-6);
    worst_truth = std::max(worst_truth, rel(truth.rate(H, x), rate));
  }
  EXPECT_GT(worst_truth, 1e-3);
}

// ------------------------------------------------------------------- [6]: passivity-based HZD

struct Reduced {
  Mat4 Mbar;
  Vec4 Nbar;
};
Reduced reduced(const Vec5& q, const Vec5& dq) {
  const Mat5 M = model().mass_matrix(q);
  const Vec5 N = model().coriolis_matrix(q, dq) * dq + model().gravity_vector(q);
  const Vec4 Mau = M.block<4, 1>(0, 4);
  return {M.topLeftCorner<4, 4>() - Mau * Mau.transpose() / M(4, 4), N.head<4>() - Mau * N[4] / M(4, 4)};
}

TEST(PassivityHzd, LyapunovIsRecomputedVAndItsRateIsMinusDampingPower) {
  PassivityHzd c(model(), gait(), kKpPbc, kKdPbc);
  const Flow flow{c};
  Vec4 u;
  for (const X& x : sample_states(c, 21, 1e-6)) {
    const Vec5 q = Q(x), dq = Dq(x);
    ASSERT_EQ(c.compute(q, dq, u), Status::kOk);
    const ThetaTerms t = theta_terms(q, dq);
    const Vec4 y = q.head<4>() - t.hd, dy = dq.head<4>() - t.dhd * t.dtheta;
    EXPECT_LT(test::error(c.output(), y), 1e-12);
    EXPECT_LT(test::error(c.output_rate(), dy), 1e-10);
    const Mat4 Mbar = reduced(q, dq).Mbar;
    const double V = 0.5 * dy.dot(Mbar * dy) + 0.5 * y.dot(kKpPbc * y);
    EXPECT_NEAR(c.lyapunov(), V, 1e-10 * V);
    const double rate = -dy.dot(kKdPbc * dy);
    EXPECT_NEAR(c.lyapunov_rate(), rate, 1e-9 * std::abs(rate));
    const double measured = flow.rate(
        [&](const X& z) {
          Vec4 v;
          c.compute(Q(z), Dq(z), v);
          return c.lyapunov();
        },
        x);
    EXPECT_LT(rel(measured, rate), 1e-6) << "dV/dt " << measured << " vs " << rate;
  }
}

TEST(PassivityHzd, ReducedDynamicsAndLawWithActualThetaAcceleration) {
  PassivityHzd c(model(), gait(), kKpPbc, kKdPbc);
  const Flow flow{c};
  Vec4 u;
  for (const X& x : sample_states(c, 22, 1e-6)) {
    const Vec5 q = Q(x), dq = Dq(x);
    ASSERT_EQ(c.compute(q, dq, u), Status::kOk);
    Vec5 ddq;
    ASSERT_EQ(model().forward_dynamics(q, dq, u, ddq), Status::kOk);
    const ThetaTerms t = theta_terms(q, dq);
    const double ddtheta = t.grad.dot(ddq) + t.curvature;
    const Vec4 y = q.head<4>() - t.hd, dy = dq.head<4>() - t.dhd * t.dtheta;
    const Vec4 hdd = t.ddhd * t.dtheta * t.dtheta + t.dhd * ddtheta;
    const Vec4 ddy = ddq.head<4>() - hdd;
    const Reduced r = reduced(q, dq);
    const Mat4 L = 0.5 * flow.rate([&](const X& z) { return reduced(Q(z), Dq(z)).Mbar; }, x);
    const Vec4 a = r.Mbar * ddy, b = (L + kKdPbc) * dy, k = kKpPbc * y;
    const double scale = std::max({a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff(), k.cwiseAbs().maxCoeff()});
    EXPECT_LT((a + b + k).cwiseAbs().maxCoeff(), 1e-7 * scale) << (a + b + k).transpose();
    const Vec4 law = r.Mbar * hdd - (k + b) + r.Nbar;
    EXPECT_LT((u - law).cwiseAbs().maxCoeff(), 1e-7 * std::max(1.0, u.cwiseAbs().maxCoeff()));
  }
}

// ---------------------------------------------------------------------- IO linearization

TEST(IoLinearization, OutputDynamicsAreExactlyTheLinearPd) {
  IoLinearization c(model(), gait(), kKpIol, kKdIol);
  Vec4 u;
  for (const X& x : sample_states(c, 31, 1e-8)) {
    const Vec5 q = Q(x), dq = Dq(x);
    ASSERT_EQ(c.compute(q, dq, u), Status::kOk);
    Vec5 ddq;
    ASSERT_EQ(model().forward_dynamics(q, dq, u, ddq), Status::kOk);
    const ThetaTerms t = theta_terms(q, dq);
    const double ddtheta = t.grad.dot(ddq) + t.curvature;
    const Vec4 y = q.head<4>() - t.hd, dy = dq.head<4>() - t.dhd * t.dtheta;
    const Vec4 ddy = ddq.head<4>() - t.ddhd * t.dtheta * t.dtheta - t.dhd * ddtheta;
    const Vec4 target = -kKpIol * y - kKdIol * dy;
    EXPECT_LT((ddy - target).cwiseAbs().maxCoeff(), 1e-8 * std::max(1.0, target.cwiseAbs().maxCoeff()));
    EXPECT_NEAR(c.lyapunov(), y.squaredNorm(), 1e-12 * y.squaredNorm());
  }
}

TEST(Controllers, NonFiniteStateIsAStatusNotAnException) {
  IdaPbc a(model(), gait());
  PassivityHzd b(model(), gait(), kKpPbc, kKdPbc);
  IoLinearization c(model(), gait(), kKpIol, kKdIol);
  Vec5 q = off_orbit().first, dq = off_orbit().second;
  q[2] = std::nan("");
  Vec4 u;
  for (Controller* ctl : {static_cast<Controller*>(&a), static_cast<Controller*>(&b), static_cast<Controller*>(&c)}) {
    EXPECT_EQ(ctl->compute(q, dq, u), Status::kNotFinite) << ctl->name();
    EXPECT_EQ(ctl->compute(off_orbit().first, dq * std::numeric_limits<double>::infinity(), u), Status::kNotFinite)
        << ctl->name();
  }
  EXPECT_STREQ(a.name(), "ida-pbc");
  EXPECT_STREQ(b.name(), "pbc");
  EXPECT_STREQ(c.name(), "io-lin");
}

// ------------------------------------------------------------------------------------- gains

enum class Kind { kIda, kPbc, kIol };
const char* const kNames[3][2] = {{"R1", "R2"}, {"Kp", "Kd"}, {"Kp", "Kd"}};

void construct(Kind kind, const Mat4& a, const Mat4& b, const Gait& g = gait()) {
  switch (kind) {
    case Kind::kIda: IdaPbc(model(), g, a, b); break;
    case Kind::kPbc: PassivityHzd(model(), g, a, b); break;
    case Kind::kIol: IoLinearization(model(), g, a, b); break;
  }
}

TEST(Gains, BadGainsThrowErrorNamingTheGain) {
  const Mat4 good = 200.0 * Mat4::Identity();
  Mat4 nonsym = good;
  nonsym(0, 3) += 1.0;
  const Mat4 indefinite = Vec4(200.0, 100.0, -1.0, 50.0).asDiagonal();
  Mat4 nan = good, inf = good;
  nan(1, 1) = std::nan("");
  inf(2, 2) = std::numeric_limits<double>::infinity();
  const std::pair<const char*, Mat4> bad[] = {{"non-symmetric", nonsym}, {"indefinite", indefinite},
                                             {"zero", Mat4::Zero()},   {"negative", -good},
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
  EXPECT_NO_THROW(check_gain(1e-3 * Mat4::Identity(), "Kd"));
  try {
    check_gain(-Mat4::Identity(), "my gain");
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
        construct(kind, 200.0 * Mat4::Identity(), 200.0 * Mat4::Identity(), g);
        ADD_FAILURE() << "gait with theta- = theta+ + " << shift << " accepted";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("theta"), std::string::npos) << e.what();
      }
    }
  }
}

// Compile-time: the control step cannot throw.
static_assert(noexcept(std::declval<IdaPbc&>().compute(std::declval<const Vec5&>(), std::declval<const Vec5&>(),
                                                       std::declval<Vec4&>())));
static_assert(noexcept(std::declval<PassivityHzd&>().compute(std::declval<const Vec5&>(),
                                                             std::declval<const Vec5&>(), std::declval<Vec4&>())));
static_assert(noexcept(std::declval<IoLinearization&>().compute(std::declval<const Vec5&>(),
                                                                std::declval<const Vec5&>(), std::declval<Vec4&>())));
static_assert(noexcept(std::declval<Controller&>().compute(std::declval<const Vec5&>(), std::declval<const Vec5&>(),
                                                           std::declval<Vec4&>())));
static_assert(noexcept(std::declval<Simulator&>().advance_to(1.0)));
static_assert(noexcept(std::declval<Simulator&>().run()));

}  // namespace
}  // namespace bipedpbc
