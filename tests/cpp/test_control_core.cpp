// The embedded core (bipedpbc::control): its noexcept set-up refuses what the throwing
// constructors refuse, its C API gives the full library's torques bit for bit, and the exported
// gait table is the shipped gait.
#include <gtest/gtest.h>

#include "bipedpbc/control.h"
#include "rabbit_gait.h"
#include "test_util.hpp"

namespace bipedpbc::test {
namespace {

// States along the closed loop: the off-orbit start, then a 2-step walk's samples.
std::vector<VecX> walk_states() {
  const auto law = make_controller("ida-pbc", model(), gait());
  SimulationOptions o;
  o.steps = 2;
  Simulator sim(model(), *law, o);
  sim.reset(off_orbit().q, off_orbit().dq);
  sim.run();
  std::vector<VecX> states;
  const Trajectory& t = sim.trajectory();
  for (std::size_t i = 0; i < t.q.size(); i += 37) states.push_back((VecX() << t.q[i], t.dq[i]).finished());
  return states;
}

// The laws' h_d (the Bezier polynomials in the powers of the phase) against desired()'s
// Bernstein sums, over and beyond a step, for every compiled size.
template <int N>
void expect_output_polynomial_is_the_bezier_polynomial() {
  Random rng;
  for (int n = 0; n < 20; ++n) {
    BasicVirtualConstraints<N> c;
    for (int k = 0; k <= kBezierDegree; ++k)
      for (int i = 0; i < N - 1; ++i) c.alpha(i, k) = rng.uniform(-1.5, 1.5);
    c.theta_plus = rng.uniform(-0.4, -0.1);
    c.theta_minus = rng.uniform(0.1, 0.4);
    const BasicOutputPolynomial<N> h(c);
    const double inv_span = 1.0 / (c.theta_minus - c.theta_plus);
    for (int j = 0; j <= 40; ++j) {
      const double theta = c.theta_plus + (j / 40.0 * 1.2 - 0.1) * (c.theta_minus - c.theta_plus);
      VecN<N - 1> a0, a1, a2, b0, b1, b2;
      c.desired(theta, a0, a1, a2);
      h.desired(theta, b0, b1, b2);
      EXPECT_LT((a0 - b0).cwiseAbs().maxCoeff(), 1e-12) << "h_d, N = " << N;
      EXPECT_LT((a1 - b1).cwiseAbs().maxCoeff(), 1e-12 * inv_span) << "h_d', N = " << N;
      EXPECT_LT((a2 - b2).cwiseAbs().maxCoeff(), 1e-11 * inv_span * inv_span) << "h_d'', N = " << N;
    }
  }
}

TEST(ControlCore, TheLawsOutputPolynomialIsTheBezierPolynomial) {
  expect_output_polynomial_is_the_bezier_polynomial<3>();
  expect_output_polynomial_is_the_bezier_polynomial<5>();
  expect_output_polynomial_is_the_bezier_polynomial<7>();
}

TEST(ControlCore, TheExportedTableIsTheShippedGait) {
  for (int r = 0; r < kActuated; ++r)
    for (int k = 0; k <= kBezierDegree; ++k) EXPECT_EQ(rabbit_constraints.alpha[r][k], gait().alpha(r, k));
  EXPECT_EQ(rabbit_constraints.theta_plus, gait().theta_plus);
  EXPECT_EQ(rabbit_constraints.theta_minus, gait().theta_minus);
  EXPECT_EQ(rabbit_parameters.torso.mass, gait().parameters.torso.mass);
  EXPECT_EQ(rabbit_parameters.tibia.inertia, gait().parameters.tibia.inertia);
  EXPECT_EQ(rabbit_period, gait().period);
}

TEST(ControlCore, TheCApiGivesTheLibrarysTorquesBitForBit) {
  const std::vector<VecX> states = walk_states();
  ASSERT_GT(states.size(), 20u);
  const char* names[] = {"ida-pbc", "pbc", "io-lin", "pd"};
  for (int k = 0; k < 4; ++k) {
    const Gains g = controller_gains(names[k], gait());
    const auto full = make_controller(names[k], model(), gait(), g);
    bipedpbc_controller storage;
    ASSERT_EQ(bipedpbc_controller_init(&storage, static_cast<bipedpbc_law>(k), &rabbit_parameters,
                                       &rabbit_constraints, rabbit_gains[k][0], rabbit_gains[k][1]),
              BIPEDPBC_OK);
    EXPECT_STREQ(bipedpbc_controller_name(&storage), names[k]);
    for (const VecX& x : states) {
      const VecQ q = x.head<kDof>(), dq = x.tail<kDof>();
      ControlOutput ref;
      ASSERT_EQ(full->compute(q, dq, ref), Status::kOk);
      bipedpbc_output out;
      ASSERT_EQ(bipedpbc_controller_compute(&storage, q.data(), dq.data(), &out), BIPEDPBC_OK);
      for (int i = 0; i < kActuated; ++i) {
        EXPECT_EQ(out.u[i], ref.u[i]) << names[k];
        EXPECT_EQ(out.y[i], ref.y[i]);
        EXPECT_EQ(out.v_t[i], ref.v_t[i]);
      }
      EXPECT_EQ(out.lyapunov, ref.lyapunov);
    }
  }
}

TEST(ControlCore, InitRefusesWhatTheConstructorsRefuse) {
  Random rng(7);
  const MatU good = random_spd<kActuated>(rng, 1.0, 10.0);
  MatU asymmetric = good;
  asymmetric(0, 1) += 1.0;
  const MatU indefinite = good - 20.0 * MatU::Identity();
  MatU nan = good;
  nan(2, 2) = std::nan("");
  for (const MatU& K : {good, asymmetric, indefinite, nan, MatU(MatU::Zero())}) {
    control::IdaPbc law;
    const Status s = law.init(model(), gait(), good, K);
    bool threw = false;
    try {
      IdaPbc(model(), gait(), good, K);
    } catch (const Error&) {
      threw = true;
    }
    EXPECT_EQ(s != Status::kOk, threw);
    EXPECT_EQ(law.ready(), s == Status::kOk);
  }
  control::PassivityHzd unset;
  ControlOutput out;
  EXPECT_EQ(unset.compute(off_orbit().q, off_orbit().dq, out), Status::kNotInitialized);
  VirtualConstraints backward = gait();
  std::swap(backward.theta_plus, backward.theta_minus);
  EXPECT_EQ(unset.init(model(), backward, good, good), Status::kInvalidArgument);
  EXPECT_FALSE(unset.ready());
}

TEST(ControlCore, ModelInitRefusesInvalidParametersAndKeepsItsOwn) {
  Model m;
  Parameters p = Parameters::rabbit();
  p.femur.com = 2.0;  // off the link
  EXPECT_EQ(m.init(p), Status::kInvalidArgument);
  EXPECT_EQ(m.parameters().femur.com, Parameters::rabbit().femur.com);
  EXPECT_STREQ(p.check().field, "femur.com");
  EXPECT_THROW(Model{p}, Error);
  p.femur.com = 0.2;
  EXPECT_EQ(m.init(p), Status::kOk);
  EXPECT_EQ(m.parameters().femur.com, 0.2);
  EXPECT_FALSE(Parameters::rabbit().check());
}

}  // namespace
}  // namespace bipedpbc::test
