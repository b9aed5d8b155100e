// Walking any robot: RobotGait, the zero dynamics, the set-up helpers and RobotSimulator<N>. For
// five links each is checked against RABBIT's own (ZeroDynamics, make_invariant_gait, Simulator);
// the shipped three- and seven-link gaits are walked from the documented off-orbit start.
#include <gtest/gtest.h>

#include <string>

#include "bipedpbc/errors.hpp"
#include "bipedpbc/robot_simulator.hpp"
#include "bipedpbc/setup.hpp"
#include "bipedpbc/simulator.hpp"
#include "bipedpbc/zero_dynamics.hpp"
#include "test_util.hpp"

using namespace bipedpbc;
using bipedpbc::test::expect_error_contains;

namespace {

std::string data_file(const std::string& name) { return std::string(BIPEDPBC_DATA_DIR) + "/" + name; }

// RABBIT's shipped gait as a RobotGait<5> of RABBIT's description.
RobotGait<5> rabbit_robot_gait(const Gait& g) {
  RobotGait<5> r;
  r.alpha = g.alpha;
  r.theta_plus = g.theta_plus;
  r.theta_minus = g.theta_minus;
  r.period = g.period;
  r.step_length = g.step_length;
  r.robot = RobotDescription::from_parameters(g.parameters);
  return r;
}

double relative(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }

}  // namespace

TEST(RobotZeroDynamics, FiveLinkEqualsRabbits) {
  const Gait gait = Gait::load(data_file("rabbit_T0.5_S0.4.json"));
  const RobotGait<5> rgait = rabbit_robot_gait(gait);
  const ZeroDynamics zd(Model(gait.parameters), gait);
  const RobotZeroDynamics<5> rzd(RobotModel<5>(rgait.robot), rgait);
  const auto& a = zd.analysis();
  const auto& b = rzd.analysis();
  ASSERT_TRUE(a.periodic && b.periodic);
  EXPECT_LT(relative(b.delta2, a.delta2), 1e-13);
  EXPECT_LT(relative(b.zeta_minus, a.zeta_minus), 1e-12);
  EXPECT_LT(relative(b.period, a.period), 1e-13);
  EXPECT_LT(relative(b.step_length, a.step_length), 1e-14);
  EXPECT_LT((b.impact.impulse - a.impact.impulse).cwiseAbs().maxCoeff(), 1e-11);
  const auto sa = zd.sample(9);
  const auto sb = rzd.sample(9);
  for (int i = 0; i < 9; ++i) {
    EXPECT_LT((sb[i].q - sa[i].q).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((sb[i].dq - sa[i].dq).cwiseAbs().maxCoeff(), 1e-11);
    EXPECT_LT((sb[i].u - sa[i].u).cwiseAbs().maxCoeff(), 1e-9);  // N m, of O(100)
    EXPECT_LT(std::abs(sb[i].time - sa[i].time), 1e-13);
  }
}

TEST(RobotGait, FiveLinkInvariantGaitEqualsRabbits) {
  const Gait gait = Gait::load(data_file("rabbit_T0.5_S0.4.json"));
  const FreeCoefficients free = gait.alpha.rightCols<5>();
  const Gait a = make_invariant_gait(Model(gait.parameters), free);
  const RobotGait<5> b = make_invariant_gait<5>(RobotModel<5>(RobotDescription::from_parameters(gait.parameters)), free);
  EXPECT_LT((b.alpha - a.alpha).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT(std::abs(b.theta_plus - a.theta_plus), 1e-15);
  EXPECT_LT(std::abs(b.theta_minus - a.theta_minus), 1e-15);
  EXPECT_NO_THROW(b.check_against(RobotModel<5>(b.robot)));
}

TEST(RobotGait, FilesRoundTripAndBadOnesAreRefused) {
  const RobotGait<3> g = RobotGait<3>::load(data_file("three_link_T0.6_S0.6.json"));
  EXPECT_EQ(g.robot.name, "three_link");
  const RobotGait<3> back = RobotGait<3>::from_json(g.to_json());
  EXPECT_EQ(back.alpha, g.alpha);
  EXPECT_EQ(back.theta_plus, g.theta_plus);
  EXPECT_EQ(back.robot.to_json(), g.robot.to_json());
  EXPECT_EQ(gait_file_dof(g.to_json()), 3);
  const std::string rabbit = Gait::load(data_file("rabbit_T0.5_S0.4.json")).to_json();
  EXPECT_EQ(gait_file_dof(rabbit), 0);
  expect_error_contains([&] { RobotGait<5>::from_json(rabbit); }, "load it as a Gait");
  expect_error_contains([&] { RobotGait<7>::from_json(g.to_json()); }, "its robot has 3 coordinates, not 7");
  expect_error_contains([&] { Gait::from_json(g.to_json()); }, "load it as a RobotGait");
  std::string text = g.to_json();
  text.replace(text.find("\"alpha\": ["), 10, "\"alpha\": [[0,0,0,0,0,0,0],");
  expect_error_contains([&] { RobotGait<3>::from_json(text); }, "\"alpha\" must be a 2 x 7 array");
}

TEST(RobotSetUp, FiveLinkGainsAndStartEqualRabbits) {
  const Gait gait = Gait::load(data_file("rabbit_T0.5_S0.4.json"));
  const RobotGait<5> rgait = rabbit_robot_gait(gait);
  const RobotModel<5> model(rgait.robot);
  for (const char* name : {"ida-pbc", "pbc", "io-lin", "pd"}) {
    const Gains k = controller_gains(name, gait);
    const RobotGains<5> r = robot_gains<5>(name, model, rgait);
    const auto& names = controller_spec(name).gains;
    EXPECT_LT((r.gain1 - k.at(names[0])).cwiseAbs().maxCoeff(), 1e-9 * k.at(names[0]).cwiseAbs().maxCoeff()) << name;
    EXPECT_LT((r.gain2 - k.at(names[1])).cwiseAbs().maxCoeff(), 1e-9 * k.at(names[1]).cwiseAbs().maxCoeff()) << name;
  }
  expect_error_contains([&] { robot_gains<5>("lqr", model, rgait); }, "unknown controller 'lqr'");
  const State a = off_orbit_state(Model(gait.parameters), gait);
  const RobotState<5> b = robot_off_orbit_state<5>(model, rgait);
  EXPECT_LT((b.q - a.q).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT((b.dq - a.dq).cwiseAbs().maxCoeff(), 1e-11);
}

// Both simulators restart CVODE at every control instant here, so they integrate the same
// closed loop; they differ only in the model's rounding and in root functions that never fire.
TEST(RobotSimulator, FiveLinkWalksAsRabbitsSimulator) {
  const Gait gait = Gait::load(data_file("rabbit_T0.5_S0.4.json"));
  const RobotGait<5> rgait = rabbit_robot_gait(gait);
  const RobotModel<5> model(rgait.robot);
  for (const double period : {1e-3, 0.0}) {
    SimulationOptions opt;
    opt.control_period = period;
    opt.restart_at_samples = true;
    opt.steps = 5;
    const auto controller = make_controller("ida-pbc", Model(gait.parameters), gait);
    Simulator rabbit(Model(gait.parameters), *controller, opt);
    const State x = off_orbit_state(Model(gait.parameters), gait);
    rabbit.reset(x.q, x.dq);
    ASSERT_EQ(rabbit.run(), Outcome::kCompleted) << rabbit.reason();
    const RobotGains<5> k = robot_gains<5>("ida-pbc", model, rgait);
    RobotSimulator<5> robot(model, RobotLaw<5>(model, rgait, "ida-pbc", k.gain1, k.gain2), rgait, opt);
    robot.reset(x.q, x.dq);
    ASSERT_EQ(robot.run(), Outcome::kCompleted) << robot.reason();
    // Measured: 1e-13 under the hold; 5e-9 continuous, where the law inside the right-hand side
    // passes the models' rounding on to CVODE's step choice.
    const double tol = period > 0 ? 1e-11 : 1e-7;
    for (int i = 0; i < 5; ++i) {
      EXPECT_NEAR(robot.steps()[i].period, rabbit.steps()[i].period, tol) << "step " << i << ", period " << period;
      EXPECT_NEAR(robot.steps()[i].length, rabbit.steps()[i].length, tol) << "step " << i;
      EXPECT_LT((robot.steps()[i].dq_plus - rabbit.steps()[i].dq_plus).cwiseAbs().maxCoeff(), 1e4 * tol);
    }
    EXPECT_EQ(robot.trajectory().t.size(), rabbit.trajectory().t.size());
  }
}

// A start whose swing foot comes down behind the stance foot at once (the off-orbit start with
// noise): both simulators call it a fall, with the same words.
TEST(RobotSimulator, FiveLinkFallsAsRabbitsWhenTheFootLandsBehind) {
  const Gait gait = Gait::load(data_file("rabbit_T0.5_S0.4.json"));
  const RobotGait<5> rgait = rabbit_robot_gait(gait);
  const RobotModel<5> model(rgait.robot);
  VecQ q, dq;
  q << 0.6878144703746155, 0.029950191446792906, 0.40289028538451227, 0.21901493272754508, 0.2347824810116419;
  dq << -1.7006254125346532, 0.2587552119655861, 0.35031115670898816, 2.559553038120294, -0.5746834545654578;
  const auto controller = make_controller("ida-pbc", Model(gait.parameters), gait);
  Simulator rabbit(Model(gait.parameters), *controller);
  rabbit.reset(q, dq);
  ASSERT_EQ(rabbit.run(), Outcome::kFell);
  const RobotGains<5> k = robot_gains<5>("ida-pbc", model, rgait);
  RobotSimulator<5> robot(model, RobotLaw<5>(model, rgait, "ida-pbc", k.gain1, k.gain2), rgait);
  robot.reset(q, dq);
  ASSERT_EQ(robot.run(), Outcome::kFell);
  EXPECT_NE(robot.reason().find("swing foot hit the ground behind the stance foot"), std::string::npos) << robot.reason();
  EXPECT_EQ(robot.reason(), rabbit.reason());
}

// advance_to stops at the first control instant at or after its target; run() goes on from there.
TEST(RobotSimulator, AdvancesInPiecesAsInOneRun) {
  const RobotGait<3> gait = RobotGait<3>::load(data_file("three_link_T0.6_S0.6.json"));
  const RobotModel<3> model(gait.robot);
  const RobotGains<3> k = robot_gains<3>("pbc", model, gait);
  const RobotLaw<3> law(model, gait, "pbc", k.gain1, k.gain2);
  const RobotState<3> x = robot_off_orbit_state<3>(model, gait);
  SimulationOptions opt;
  opt.steps = 3;
  RobotSimulator<3> whole(model, law, gait, opt), pieces(model, law, gait, opt);
  whole.reset(x.q, x.dq);
  ASSERT_EQ(whole.run(), Outcome::kCompleted);
  pieces.reset(x.q, x.dq);
  EXPECT_EQ(pieces.advance_to(0.25), Outcome::kRunning);
  EXPECT_NEAR(pieces.time(), 0.25, 1e-12);
  ASSERT_EQ(pieces.run(), Outcome::kCompleted);
  EXPECT_EQ(pieces.trajectory().t.size(), whole.trajectory().t.size());
  EXPECT_EQ(pieces.steps().back().t_impact, whole.steps().back().t_impact);
  opt.steps = kMaxSteps;
  expect_error_contains([&] { RobotSimulator<3>(model, law, gait, opt); }, "ask for fewer steps or record = false");
}

template <int N>
void walks_its_gait(const std::string& file) {
  const RobotGait<N> gait = RobotGait<N>::load(data_file(file));
  const RobotModel<N> model(gait.robot);
  const RobotState<N> x = robot_off_orbit_state<N>(model, gait);
  for (const char* law : {"ida-pbc", "pbc", "io-lin"}) {
    const RobotGains<N> k = robot_gains<N>(law, model, gait);
    RobotSimulator<N> sim(model, RobotLaw<N>(model, gait, law, k.gain1, k.gain2), gait);
    sim.reset(x.q, x.dq);
    ASSERT_EQ(sim.run(), Outcome::kCompleted) << law << ": " << sim.reason();
    ASSERT_EQ(sim.steps_completed(), 20);
    for (int i = 15; i < 20; ++i) {
      EXPECT_LT(std::abs(sim.steps()[i].period - gait.period), 5e-3 * gait.period) << law << " step " << i;
      EXPECT_LT(std::abs(sim.steps()[i].length - gait.step_length), 5e-3 * gait.step_length) << law << " step " << i;
    }
  }
  // Too slow a start: theta stops and the robot falls back, which the simulator says.
  const RobotGains<N> k = robot_gains<N>("ida-pbc", model, gait);
  RobotSimulator<N> slow(model, RobotLaw<N>(model, gait, "ida-pbc", k.gain1, k.gain2), gait);
  slow.reset(x.q, 0.2 * x.dq);
  EXPECT_EQ(slow.run(), Outcome::kFell);
  EXPECT_FALSE(slow.reason().empty());
}

TEST(RobotSimulator, ThreeLinkWalksItsShippedGait) { walks_its_gait<3>("three_link_T0.6_S0.6.json"); }
TEST(RobotSimulator, SevenLinkWalksItsShippedGait) { walks_its_gait<7>("seven_link_T0.5_S0.4.json"); }

TEST(RobotSimulator, RefusesWhatOnlyRabbitsSimulatorHas) {
  const RobotGait<3> gait = RobotGait<3>::load(data_file("three_link_T0.6_S0.6.json"));
  const RobotModel<3> model(gait.robot);
  const RobotGains<3> k = robot_gains<3>("ida-pbc", model, gait);
  const RobotLaw<3> law(model, gait, "ida-pbc", k.gain1, k.gain2);
  SimulationOptions opt;
  opt.actuators.torque_limit = 150;
  expect_error_contains([&] { RobotSimulator<3>(model, law, gait, opt); }, "real-robot conditions");
  RobotSimulator<3> sim(model, law, gait);
  RobotModel<3>::Vec q = RobotModel<3>::Vec::Zero();
  q[0] = NAN;
  expect_error_contains([&] { sim.reset(q, q); }, "NaN or Inf");
}
