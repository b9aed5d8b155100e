// Real-robot conditions (hardware.hpp): the motors (saturation, rate limit, lag), the sensors
// (quantization, noise, delay, velocity estimates), and what they do in the closed loop: the
// friction cone found by root-finding, the energy balance with the applied torque, and nothing
// changed when every switch is off.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "test_util.hpp"

namespace bipedpbc {
namespace {

using test::gait;
using test::model;
using test::Random;

// ---- the motors --------------------------------------------------------------------------------

TEST(Actuator, SaturatedTorqueNeverExceedsTheLimitAndRateLimitHolds) {
  ActuatorOptions o;
  o.torque_limit = 150.0;
  o.rate_limit = 2e4;  // N m/s: 20 N m per 1 ms instant
  Actuator a(o);
  Random rng(7);
  a.reset(0.0, rng.vec_u(-400, 400));
  EXPECT_LE(a.torque(0.0).cwiseAbs().maxCoeff(), 150.0);
  VecU last = a.target();
  for (int k = 1; k <= 2000; ++k) {
    const double t = 1e-3 * k;
    a.command(t, rng.vec_u(-400, 400));
    const VecU u = a.torque(t);
    ASSERT_LE(u.cwiseAbs().maxCoeff(), 150.0) << "instant " << k;
    ASSERT_LE((u - last).cwiseAbs().maxCoeff(), 2e4 * 1e-3 * (1 + 1e-12)) << "instant " << k;
    EXPECT_EQ(a.saturated(), u.cwiseAbs().maxCoeff() == 150.0);
    last = u;
  }
}

TEST(Actuator, LagIsFirstOrderAndImpactsRelabelTheMotors) {
  ActuatorOptions o;
  o.time_constant = 5e-3;
  Actuator a(o);
  const VecU u0 = (VecU() << 10, -20, 30, -40).finished(), u1 = (VecU() << 50, 0, -10, 5).finished();
  a.reset(1.0, u0);
  EXPECT_EQ(a.torque(1.0), u0);  // no transient at the start
  a.command(1.0, u1);
  for (double s : {0.0, 1e-3, 5e-3, 2e-2}) {
    const VecU expected = u1 + (u0 - u1) * std::exp(-s / 5e-3);
    EXPECT_LT((a.torque(1.0 + s) - expected).cwiseAbs().maxCoeff(), 1e-12) << s;
  }
  const VecU before = a.torque(1.002);
  a.impact();
  EXPECT_EQ(a.torque(1.002), relabel_joints(before));  // the same motors, now the other labelling
  EXPECT_EQ(relabel_joints(relabel_joints(u0)), u0);
}

// ---- the sensors -------------------------------------------------------------------------------

VecQ state(int k) {  // a smooth test motion
  VecQ q;
  for (int i = 0; i < kDof; ++i) q[i] = 0.3 * std::sin(0.7 * k * 1e-2 + i) + 0.01 * i;
  return q;
}

TEST(Sensor, QuantizedReadingsLieOnTheGrid) {
  SensingOptions o;
  o.encoder_resolution = 2 * M_PI / 16384;
  o.noise_std = 1e-3;
  o.noise_seed = 5;
  Sensor s(o, 1e-3);
  s.reset(state(0), VecQ::Zero());
  for (int k = 1; k < 500; ++k) {
    const Sensor::Reading& r = s.sample(state(k), VecQ::Zero());
    for (int i = 0; i < kDof; ++i) {
      const double counts = r.q[i] / o.encoder_resolution;
      ASSERT_NEAR(counts, std::round(counts), 1e-9) << "instant " << k << " angle " << i;
      ASSERT_NEAR(r.q[i], state(k)[i], 0.5 * o.encoder_resolution + 6 * o.noise_std);
    }
  }
}

TEST(Sensor, NoiseIsSeededAndHasTheGivenSpread) {
  SensingOptions o;
  o.noise_std = 2e-3;
  o.noise_seed = 11;
  Sensor a(o, 1e-3), b(o, 1e-3);
  a.reset(VecQ::Zero(), VecQ::Zero());
  b.reset(VecQ::Zero(), VecQ::Zero());
  double sum = 0, sum2 = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const VecQ ra = a.sample(VecQ::Zero(), VecQ::Zero()).q, rb = b.sample(VecQ::Zero(), VecQ::Zero()).q;
    ASSERT_EQ(ra, rb);  // same seed, same draws
    sum += ra.sum();
    sum2 += ra.squaredNorm();
  }
  const double m = sum / (n * kDof), sd = std::sqrt(sum2 / (n * kDof) - m * m);
  EXPECT_LT(std::abs(m), 4 * o.noise_std / std::sqrt(n * kDof));
  EXPECT_NEAR(sd, o.noise_std, 0.03 * o.noise_std);  // 20000 draws: the spread's error is ~0.5 %
  o.noise_seed = 12;
  Sensor c(o, 1e-3);
  c.reset(VecQ::Zero(), VecQ::Zero());
  EXPECT_NE(c.sample(VecQ::Zero(), VecQ::Zero()).q, a.reset(VecQ::Zero(), VecQ::Zero()).q);
}

TEST(Sensor, DelayShiftsByExactlyKSamples) {
  for (int k : {0, 1, 3, kMaxDelaySamples}) {
    SensingOptions o;
    o.delay_samples = k;
    Sensor s(o, 1e-3);
    s.reset(state(0), VecQ::Zero());
    for (int j = 1; j < 60; ++j) {
      const VecQ dq = VecQ::Constant(j);
      const Sensor::Reading& r = s.sample(state(j), dq);
      const int seen = std::max(j - k, 0);
      ASSERT_EQ(r.q, state(seen)) << "delay " << k << " instant " << j;
      ASSERT_EQ(r.dq, seen > 0 ? VecQ::Constant(seen) : VecQ::Zero()) << "delay " << k << " instant " << j;
    }
  }
}

TEST(Sensor, DifferenceAndFilteredVelocities) {
  SensingOptions o;
  o.encoder_resolution = 1e-4;
  o.velocity = VelocitySource::kDifference;
  const double T = 1e-3;
  Sensor diff(o, T);
  o.velocity = VelocitySource::kFiltered;
  o.velocity_cutoff = 300.0;
  Sensor filt(o, T);
  const VecQ v0 = VecQ::Constant(0.25);
  diff.reset(state(0), v0);
  filt.reset(state(0), v0);
  VecQ last = diff.last_reading(), estimate = v0;
  const double alpha = 300.0 * T / (1 + 300.0 * T);
  for (int k = 1; k < 100; ++k) {
    const Sensor::Reading& d = diff.sample(state(k), VecQ::Zero());
    const VecQ reading = d.q;
    EXPECT_LT((d.dq - (reading - last) / T).cwiseAbs().maxCoeff(), 1e-9);
    estimate += alpha * ((reading - last) / T - estimate);
    EXPECT_LT((filt.sample(state(k), VecQ::Zero()).dq - estimate).cwiseAbs().maxCoeff(), 1e-9);
    last = reading;
  }
}

TEST(Sensor, AnImpactRelabelsTheHistoryAndTagsTheReadings) {
  SensingOptions o;
  o.delay_samples = 2;
  o.velocity = VelocitySource::kDifference;
  Sensor s(o, 1e-3);
  s.reset(state(0), VecQ::Zero());
  for (int j = 1; j <= 5; ++j) s.sample(state(j), VecQ::Zero());
  const VecQ predicted = VecQ::Constant(0.5);
  s.impact(Model::relabel(state(5)), predicted);
  EXPECT_EQ(s.impacts(), 1);
  EXPECT_EQ(s.last_reading(), Model::relabel(state(5)));
  const Sensor::Reading& r6 = s.sample(Model::relabel(state(6)), VecQ::Zero());
  EXPECT_EQ(r6.impacts, 0);  // two instants late: read before the impact, in the old labelling
  EXPECT_EQ(r6.q, state(4));
  EXPECT_EQ(s.velocity(), predicted);  // no difference across the jump
  s.sample(Model::relabel(state(7)), VecQ::Zero());
  const Sensor::Reading& r8 = s.sample(Model::relabel(state(8)), VecQ::Zero());
  EXPECT_EQ(r8.impacts, 1);
  EXPECT_EQ(r8.q, Model::relabel(state(6)));
  EXPECT_EQ(r8.dq, predicted);  // the first instant after the impact kept the prediction
}

TEST(HardwareOptions, BadValuesAreErrorsNamingThem) {
  auto expect_error = [](auto f, const std::string& words) {
    try {
      f();
      ADD_FAILURE() << "no Error for " << words;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expect_error([] { ActuatorOptions o; o.torque_limit = -1; o.validate(); }, "torque_limit");
  expect_error([] { ActuatorOptions o; o.time_constant = std::nan(""); o.validate(); }, "time_constant");
  expect_error([] { SensingOptions o; o.delay_samples = kMaxDelaySamples + 1; o.validate(); }, "delay_samples");
  expect_error([] { SensingOptions o; o.velocity_cutoff = 0; o.validate(); }, "velocity_cutoff");
  expect_error([] { velocity_source_from_string("kalman"); }, "'exact', 'difference' or 'filtered'");
  expect_error([] {
    SimulationOptions o;
    o.control_period = 0;
    o.sensing.encoder_resolution = 1e-3;
    o.validate();
  }, "control_period > 0");
}

// ---- in the closed loop ------------------------------------------------------------------------

struct ClosedLoop {
  std::unique_ptr<Controller> controller;
  std::unique_ptr<Simulator> sim;
};
ClosedLoop walk(const SimulationOptions& opt, const State& start, const std::string& law = "ida-pbc") {
  ClosedLoop r{make_controller(law, model(), gait()), nullptr};
  r.sim = std::make_unique<Simulator>(model(), *r.controller, opt);
  r.sim->reset(start.q, start.dq);
  r.sim->run();
  return r;
}
const State& orbit() {
  static const State s = orbit_state(model(), gait(), gait().theta_plus);
  return s;
}

TEST(RealRobot, AllSwitchesExplicitlyOffIsTheIdealSimulatorBitForBit) {
  SimulationOptions ideal, off;
  off.actuators = ActuatorOptions{0.0, 0.0, 0.0};
  off.sensing.encoder_resolution = 0.0;
  off.sensing.delay_samples = 0;
  off.sensing.velocity = VelocitySource::kExact;
  ideal.steps = off.steps = 3;
  const ClosedLoop a = walk(ideal, test::off_orbit()), b = walk(off, test::off_orbit());
  ASSERT_EQ(a.sim->outcome(), Outcome::kCompleted);
  const Trajectory &ta = a.sim->trajectory(), &tb = b.sim->trajectory();
  ASSERT_EQ(ta.t.size(), tb.t.size());
  for (size_t i = 0; i < ta.t.size(); ++i) {
    ASSERT_EQ(ta.t[i], tb.t[i]);
    ASSERT_EQ(ta.q[i], tb.q[i]);
    ASSERT_EQ(ta.u[i], tb.u[i]);
  }
  EXPECT_EQ(a.sim->stats().saturated_samples, 0);
  EXPECT_EQ(a.sim->stats().samples, b.sim->stats().samples);
}

TEST(RealRobot, SaturatedWalkRecordsTheAppliedTorqueAndTheEnergyBalanceHoldsWithIt) {
  // From the orbit the laws ask up to 23 N m; a 15 N m limit saturates some instants.
  SimulationOptions opt;
  opt.steps = 3;
  opt.actuators.torque_limit = 15.0;
  const ClosedLoop r = walk(opt, orbit());
  const Trajectory& tr = r.sim->trajectory();
  const RunStats& st = r.sim->stats();
  EXPECT_GT(st.saturated_fraction(), 0.01);
  EXPECT_LE(st.peak_torque, 15.0);
  double worst = 0;
  for (size_t i = 0; i + 1 < tr.t.size(); ++i) {
    ASSERT_LE(tr.u[i].cwiseAbs().maxCoeff(), 15.0) << "sample " << i;
    if (tr.step[i + 1] != tr.step[i]) continue;
    const double dE = model().energy(tr.q[i + 1], tr.dq[i + 1]) - model().energy(tr.q[i], tr.dq[i]);
    const VecU dqa = tr.q[i + 1].head<kActuated>() - tr.q[i].head<kActuated>();
    worst = std::max(worst, std::abs(dE - tr.u[i].dot(dqa)) / (opt.rtol * (1 + std::abs(dE))));
  }
  EXPECT_LT(worst, 1e4) << "energy balance residual with the saturated torque, in units of rtol (1 + |dE|)";
}

TEST(RealRobot, FrictionConeIsCheckedAtTheInstantsAndFoundBetweenThemByRootFinding) {
  // On the orbit the stance foot uses up to |F_t|/F_n = 0.54, late in the step. Measured: with
  // mu = 0.5 the torque update of an instant first pushes the ratio past mu (checked there);
  // with mu = 0.53 the ratio first reaches mu between instants (found by the root function).
  for (double mu : {0.5, 0.53}) {
    SimulationOptions opt;
    opt.enforce_friction = true;
    opt.friction = mu;
    const ClosedLoop r = walk(opt, orbit());
    ASSERT_EQ(r.sim->outcome(), Outcome::kFell);
    EXPECT_NE(r.sim->reason().find("slip"), std::string::npos) << r.sim->reason();
    VecQ ddq;
    Vec2 F;
    ASSERT_EQ(model().forward_dynamics(r.sim->q(), r.sim->dq(), r.sim->u(), ddq, F), Status::kOk);
    const double t = r.sim->time(), ratio = std::abs(F.x()) / F.y();
    const bool at_instant = std::abs(t / 1e-3 - std::round(t / 1e-3)) < 1e-9;
    if (mu == 0.5) {
      EXPECT_TRUE(at_instant) << t;
      EXPECT_GT(ratio, mu);
    } else {
      EXPECT_FALSE(at_instant) << t;
      EXPECT_NEAR(ratio, mu, 1e-6);
    }
  }
  // Not enforced: the walk completes and reports the ratio it needed.
  SimulationOptions opt;
  opt.steps = 2;
  const ClosedLoop free = walk(opt, orbit());
  ASSERT_EQ(free.sim->outcome(), Outcome::kCompleted);
  EXPECT_NEAR(free.sim->stats().peak_friction_ratio, 0.537, 0.01);
}

/// Remembers the states it was shown (a law that holds the gait's feedforward: IDA-PBC's torque).
class Recorder final : public Controller {
 public:
  explicit Recorder(const Controller& law) : Controller(law.gait()), law_(law) {}
  const Model& model() const noexcept override { return law_.model(); }
  Status compute(const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept override {
    if (seen.size() < seen.capacity()) seen.push_back(q);
    return law_.compute(q, dq, out);
  }
  const char* name() const noexcept override { return "recorder"; }
  mutable std::vector<VecQ> seen;  // a test helper: the library's laws keep no state

 private:
  const Controller& law_;
};

TEST(RealRobot, TheControllerSeesTheStateOfKInstantsAgo) {
  const IdaPbc law = test::default_ida_pbc();
  for (int k : {1, 2}) {
    Recorder rec(law);
    rec.seen.reserve(200);
    SimulationOptions opt;
    opt.steps = 1;
    opt.sensing.delay_samples = k;
    Simulator sim(model(), rec, opt);
    sim.reset(orbit().q, orbit().dq);
    sim.advance_to(0.15);  // within the first step: no impact yet
    const Trajectory& tr = sim.trajectory();
    ASSERT_GE(rec.seen.size(), 100u);
    for (size_t j = 0; j < 100; ++j) ASSERT_EQ(rec.seen[j], tr.q[j >= static_cast<size_t>(k) ? j - k : 0]) << k << " " << j;
  }
}

TEST(RealRobot, EachConditionAloneKeepsTheOrbitWalkingWithTheDefaultGains) {
  // The ablation of docs/hardware.md from the orbit: none of these alone stops the walk.
  std::vector<SimulationOptions> cases(6);
  cases[0].actuators.torque_limit = 150.0;
  cases[1].enforce_friction = true;
  cases[2].sensing.encoder_resolution = 2 * M_PI / 16384;
  cases[3].sensing.delay_samples = 1;
  cases[4].sensing.velocity = VelocitySource::kDifference;
  cases[5].actuators.rate_limit = 1e5;
  for (size_t i = 0; i < cases.size(); ++i) {
    cases[i].steps = 5;
    const ClosedLoop r = walk(cases[i], orbit());
    EXPECT_EQ(r.sim->outcome(), Outcome::kCompleted) << "case " << i << ": " << r.sim->reason();
  }
}

TEST(RealRobot, MotorLagRestartsAtTheInstantsAndWalks) {
  SimulationOptions opt;
  opt.steps = 3;
  opt.actuators.time_constant = 1e-3;
  const ClosedLoop r = walk(opt, orbit());
  ASSERT_EQ(r.sim->outcome(), Outcome::kCompleted) << r.sim->reason();
  EXPECT_GT(r.sim->solver_restarts(), 1000);  // one per instant
  EXPECT_NEAR(r.sim->steps().back().period, gait().period, 0.01 * gait().period);
}

}  // namespace
}  // namespace bipedpbc
