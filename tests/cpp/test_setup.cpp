// The setup layer (setup.hpp): the registry of laws, their default gains, the case-study start;
// and the output PD, the law that shows how one is added.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "test_util.hpp"

namespace bipedpbc {
namespace {

using test::gait;
using test::model;

TEST(Registry, EveryLawBuildsByNameWithItsGainsAndReportsThatName) {
  std::set<std::string> names;
  for (const ControllerSpec& spec : controller_registry()) {
    EXPECT_TRUE(names.insert(spec.name).second) << "duplicate name " << spec.name;
    const Gains gains = spec.gains_at(gait(), kDefaultRate);
    ASSERT_EQ(gains.size(), spec.gains.size()) << spec.name;
    for (const std::string& g : spec.gains) EXPECT_EQ(gains.count(g), 1u) << spec.name << " " << g;
    const auto c = make_controller(spec.name, model(), gait());
    EXPECT_EQ(c->name(), spec.name);
    ControlOutput out;
    EXPECT_EQ(c->compute(test::off_orbit().q, test::off_orbit().dq, out), Status::kOk) << spec.name;
    EXPECT_TRUE(out.u.allFinite()) << spec.name;
  }
  EXPECT_EQ(names, (std::set<std::string>{"ida-pbc", "pbc", "io-lin", "pd"}));
}

TEST(Registry, DefaultGainsFollowFromTheRate) {
  const MatU I = MatU::Identity();
  EXPECT_EQ(controller_gains("ida-pbc", gait()).at("R1"), 200.0 * I);
  EXPECT_EQ(controller_gains("ida-pbc", gait(), 50.0).at("R2"), 50.0 * I);
  EXPECT_EQ(controller_gains("io-lin", gait()).at("Kp"), 40000.0 * I);
  EXPECT_EQ(controller_gains("io-lin", gait()).at("Kd"), 400.0 * I);
  const PdGains pbc = pbc_gains(gait(), 150.0);
  EXPECT_EQ(controller_gains("pbc", gait(), 150.0).at("Kp"), pbc.Kp);
  EXPECT_EQ(controller_gains("pd", gait(), 150.0).at("Kd"), pbc.Kd);
}

TEST(Registry, OverridesReplaceOnlyTheNamedGain) {
  const auto c = make_controller("ida-pbc", model(), gait(), {{"R2", 300.0 * MatU::Identity()}});
  const auto& ida = dynamic_cast<const IdaPbc&>(*c);
  EXPECT_EQ(ida.R1(), kDefaultRate * MatU::Identity());
  EXPECT_EQ(ida.R2(), 300.0 * MatU::Identity());
}

template <class F>
void expect_error(F&& f, const std::string& words) {
  try {
    f();
    ADD_FAILURE() << "no Error; expected one mentioning: " << words;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(Registry, BadNamesGainsAndRatesAreErrorsThatSayWhatIsAllowed) {
  expect_error([] { make_controller("lqr", model(), gait()); }, "choose one of ida-pbc, pbc, io-lin, pd");
  expect_error([] { make_controller("pbc", model(), gait(), {{"R1", MatU::Identity()}}); },
               "controller pbc has no gain 'R1'; its gains are Kp, Kd");
  expect_error([] { make_controller("io-lin", model(), gait(), {{"Kd", -MatU::Identity()}}); }, "Kd");
  expect_error([] { controller_gains("ida-pbc", gait(), 0.0); }, "rate must be a positive number");
  expect_error([] { controller_gains("io-lin", gait(), std::nan("")); }, "rate must be a positive number");
  expect_error([] { controller_gains("pbc", gait(), -1.0); }, "rate must be a positive number (1/s), got -1");
}

TEST(CaseStudyStart, IsTheOrbitAtThetaPlusOffsetAndSlowed) {
  const State orbit = orbit_state(model(), gait(), gait().theta_plus);
  const State start = off_orbit_state(model(), gait());
  const VecU offset = start.q.head<kActuated>() - orbit.q.head<kActuated>();
  for (int i = 0; i < kActuated; ++i) EXPECT_NEAR(offset[i], kCaseStudyQOffset[i], 1e-15);
  EXPECT_EQ(start.q[kUnactuated], orbit.q[kUnactuated]);
  EXPECT_EQ(start.dq, kCaseStudyVelocityScale * orbit.dq);
  EXPECT_NEAR(model().theta(orbit.q), gait().theta_plus, 1e-12);
}

TEST(OutputPd, IsMinusKpYMinusKdDyAndWalks) {
  const PdGains k = pbc_gains(gait());
  const OutputPd pd(model(), gait(), k.Kp, k.Kd);
  const State x = test::off_orbit();
  ControlOutput out;
  ASSERT_EQ(pd.compute(x.q, x.dq, out), Status::kOk);
  VecU hd, dhd, ddhd;
  const double theta = model().theta(x.q), dtheta = model().theta_gradient(x.q).dot(x.dq);
  gait().desired(theta, hd, dhd, ddhd);
  const VecU y = x.q.head<kActuated>() - hd, dy = x.dq.head<kActuated>() - dhd * dtheta;
  EXPECT_LT((out.y - y).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((out.dy - dy).cwiseAbs().maxCoeff(), 1e-13);
  const VecU u = -k.Kp * y - k.Kd * dy;
  EXPECT_LT((out.u - u).cwiseAbs().maxCoeff(), 1e-9 * u.cwiseAbs().maxCoeff());
  EXPECT_EQ(out.q_tilde, VecU::Zero());  // IDA-PBC's terms stay zero

  // A model-free law still walks the shipped gait from the case-study start, a little off it:
  // after 20 steps period and length within 0.1 % (measured: +0.05 %, +0.07 %; +0.18 % after 10).
  SimulationOptions opt;
  opt.steps = 20;
  Simulator sim(model(), pd, opt);
  sim.reset(x.q, x.dq);
  ASSERT_EQ(sim.run(), Outcome::kCompleted) << sim.reason();
  EXPECT_NEAR(sim.steps().back().period, gait().period, 1e-3 * gait().period);
  EXPECT_NEAR(sim.steps().back().length, gait().step_length, 1e-3 * gait().step_length);
  EXPECT_THROW(OutputPd(model(), gait(), -k.Kp, k.Kd), Error);
}

TEST(Names, StatusAndUncertaintyHaveWords) {
  for (Status s : {Status::kOk, Status::kNotPositiveDefinite, Status::kNotFinite, Status::kSolverFailure,
                   Status::kUserLawFailed})
    EXPECT_STRNE(to_string(s), "unknown status");
  EXPECT_EQ(uncertainty_from_string("signs"), Uncertainty::kSigns);
  EXPECT_EQ(uncertainty_from_string("uniform"), Uncertainty::kUniform);
  EXPECT_STREQ(to_string(Uncertainty::kUniform), "uniform");
  expect_error([] { uncertainty_from_string("gauss"); }, "'signs' or 'uniform'");
  expect_error([] { Parameters::rabbit().perturbed(0.1, 1, static_cast<Uncertainty>(0)); }, "distribution");
}

}  // namespace
}  // namespace bipedpbc
