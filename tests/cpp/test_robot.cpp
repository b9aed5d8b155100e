// Robot descriptions and RobotModel<N> for the shipped 3-, 5- and 7-link robots: the file
// format's rules, RobotModel<5> against RABBIT's hand-written Model, and the physics identities
// of every N (the SymPy reference of tests/python/test_robots.py checks the terms themselves).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>
#include <string>

#include "bipedpbc/errors.hpp"
#include "bipedpbc/hamiltonian.hpp"
#include "bipedpbc/model.hpp"
#include "bipedpbc/robot_laws.hpp"
#include "bipedpbc/robot_model.hpp"
#include "test_util.hpp"

using namespace bipedpbc;

namespace {

std::string robot_file(const char* name) { return std::string(BIPEDPBC_ROBOTS_DIR) + "/" + name + ".json"; }

template <int N>
struct Robot;
template <>
struct Robot<3> {
  static constexpr const char* name = "three_link";
};
template <>
struct Robot<5> {
  static constexpr const char* name = "rabbit";
};
template <>
struct Robot<7> {
  static constexpr const char* name = "seven_link";
};

template <class V>
V random_vector(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  V v;
  for (int i = 0; i < v.size(); ++i) v[i] = u(rng);
  return v;
}

std::string message_of(const std::string& json) {
  try {
    RobotDescription::from_json(json);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

std::string rabbit_text() { return RobotDescription::load(robot_file("rabbit")).to_json(); }

// `text` with the first `from` replaced by `to`.
std::string edited(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

}  // namespace

TEST(RobotDescription, ShippedFilesLoadWithTheirShape) {
  const RobotDescription three = RobotDescription::load(robot_file("three_link"));
  const RobotDescription rabbit = RobotDescription::load(robot_file("rabbit"));
  const RobotDescription seven = RobotDescription::load(robot_file("seven_link"));
  EXPECT_EQ(three.dof(), 3);
  EXPECT_EQ(rabbit.dof(), 5);
  EXPECT_EQ(seven.dof(), 7);
  EXPECT_EQ(rabbit.coordinate_names(),
            (std::vector<std::string>{"stance_hip", "swing_hip", "stance_knee", "swing_knee", "torso"}));
  EXPECT_EQ(rabbit.link_names(),
            (std::vector<std::string>{"stance_tibia", "stance_femur", "torso", "swing_femur", "swing_tibia"}));
  EXPECT_EQ(rabbit.point_names(), (std::vector<std::string>{"stance_foot", "stance_knee", "hip", "torso_top",
                                                            "swing_knee", "swing_foot"}));
  EXPECT_EQ(seven.point_names(),
            (std::vector<std::string>{"stance_foot", "stance_ankle", "stance_knee", "hip", "torso_top", "swing_knee",
                                      "swing_ankle", "swing_foot"}));
  EXPECT_EQ(seven.torque_limits(), (std::vector<double>{150, 150, 150, 150, 50, 50}));
  EXPECT_TRUE(rabbit.parameters() == Parameters::rabbit());
  EXPECT_THROW(three.parameters(), Error);
}

TEST(RobotDescription, RoundTripsThroughItsJson) {
  for (const char* name : {"three_link", "rabbit", "seven_link"}) {
    const RobotDescription d = RobotDescription::load(robot_file(name));
    const RobotDescription e = RobotDescription::from_json(d.to_json());
    EXPECT_EQ(e.to_json(), d.to_json()) << name;
    EXPECT_EQ(e.description, d.description);
  }
  EXPECT_EQ(RobotDescription::from_parameters().parameters(), Parameters::rabbit());
}

// A link with its CoM at the joint it turns on and no inertia: the three-link walker's swing leg
// then moves at no kinetic energy. Both model constructors refuse it, naming the cause.
TEST(RobotModel, RefusesASingularMassMatrix) {
  RobotDescription three = RobotDescription::load(robot_file("three_link"));
  EXPECT_NO_THROW(RobotModel<3>{three});
  three.stance_leg[0].link.com = three.swing_leg[0].link.com = 0.0;
  try {
    RobotModel<3> m(three);
    ADD_FAILURE() << "a singular mass matrix was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("robot 'three_link': the mass matrix is singular"), std::string::npos)
        << e.what();
  }
  Parameters p = Parameters::rabbit();
  p.femur.com = 0.0;
  p.femur.inertia = 0.0;
  EXPECT_NO_THROW(Model{p});  // the femur still carries the tibia round: regular
  p.torso.com = 0.0;
  p.torso.inertia = 0.0;  // the torso turns about the hip at no cost
  EXPECT_THROW(Model{p}, Error);
}

TEST(RobotDescription, BadFilesAreRefusedWithTheReason) {
  const std::string ok = rabbit_text();
  EXPECT_EQ(message_of(ok), "no error");
  auto refused = [&](const std::string& from, const std::string& to, const std::string& says) {
    const std::string m = message_of(edited(ok, from, to));
    EXPECT_NE(m.find(says), std::string::npos) << "edit " << from << " -> " << to << ": " << m;
  };
  refused("\"mass\": 6.8", "\"mass\": -6.8", "legs.stance[0].mass = -6.8 is invalid");
  RobotDescription off = RobotDescription::load(robot_file("rabbit"));
  off.stance_leg[1].link.com = 0.5;  // beyond the 0.4 m tibia
  EXPECT_NE(message_of(off.to_json()).find("legs.stance[1].com = 0.5 is invalid: must lie on the link"),
            std::string::npos) << message_of(off.to_json());
  // Asymmetric legs: the swing femur (the third "length": 0.4) made longer.
  std::string asym = ok;
  std::size_t at = 0;
  for (int i = 0; i < 3; ++i) at = asym.find("\"length\": 0.4", at + 1);
  asym.replace(at, 13, "\"length\": 0.45");
  EXPECT_NE(message_of(asym).find("legs.swing[0].length = 0.45 differs from legs.stance[0].length = 0.4"),
            std::string::npos)
      << message_of(asym);
  refused(",\n    \"swing_knee\"\n  ]", "\n  ]", "actuated must list every joint: \"swing_knee\" is missing");
  refused("\"swing_knee\"\n  ]", "\"swing_knee\", \"stance_hip\"\n  ]", "actuated lists \"stance_hip\" twice");
  refused("\"name\": \"rabbit\"", "\"name\": \"rab\\nbit\"", "robot name \"rab\\x0abit\" holds a control");
  refused("\"mass\": 12.0", "\"mass\": 1e300", "torso.mass = 1e+300 is invalid: must be a positive number (kg), at most 1e4");
  refused("\"stance_knee\": \"swing_knee\"", "\"stance_knee\": \"swing_hip\"",
          "relabel.stance_knee = \"swing_hip\": each stance joint must map to the swing joint");
  refused("\"friction\": 0.6", "\"friction\": 0", "friction = 0 is invalid");
  refused("\"gravity\"", "\"gravty\"", "unknown key robot.gravty");
  refused("\"format\": \"bipedpbc-robot\"", "\"format\": \"bipedpbc-gait\"", "\"format\" must be \"bipedpbc-robot\"");
  refused("\"joint\": \"swing_knee\"", "\"joint\": \"stance_knee\"", "the name \"stance_knee\" is used twice");
  // A leg of four links: outside the compiled models.
  RobotDescription four = RobotDescription::load(robot_file("seven_link"));
  four.stance_leg.push_back(four.stance_leg.back());
  four.swing_leg.push_back(four.swing_leg.back());
  four.stance_leg.back().name = "stance_toe";
  four.stance_leg.back().joint = "stance_mtp";
  four.swing_leg.back().name = "swing_toe";
  four.swing_leg.back().joint = "swing_mtp";
  try {
    four.validate();
    ADD_FAILURE() << "a nine-link robot was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("legs of 1 to 3 links"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RobotModel<3>(RobotDescription::load(robot_file("rabbit"))), Error);
  EXPECT_THROW(RobotDescription::load(robot_file("no_such_robot")), Error);
}

// RobotModel<5> of RABBIT's file computes what Model's hand-written kernels do (up to the order of
// the sums: the general form multiplies by A where Model adds).
TEST(RobotModel, FiveLinkEqualsRabbitsModel) {
  const RobotModel<5> g(RobotDescription::load(robot_file("rabbit")));
  const Model m;
  EXPECT_EQ(g.angle_map(), m.angle_map());
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const VecQ q = random_vector<VecQ>(rng, 0.8), dq = random_vector<VecQ>(rng, 2.0);
    const VecU u = random_vector<VecU>(rng, 40.0);
    const double tol = 1e-12;
    auto near = [&](const auto& a, const auto& b, const char* what) {
      EXPECT_LE((a - b).norm(), tol * (1.0 + b.norm())) << what << " at trial " << trial;
    };
    near(g.mass_matrix(q), m.mass_matrix(q), "M");
    near(g.coriolis_matrix(q, dq), m.coriolis_matrix(q, dq), "C");
    near(g.coriolis_vector(q, dq), m.coriolis_vector(q, dq), "C dq");
    near(g.gravity_vector(q), m.gravity_vector(q), "G");
    near(g.swing_foot_jacobian(q), m.swing_foot_jacobian(q), "J_foot");
    near(g.center_of_mass_jacobian(q), m.center_of_mass_jacobian(q), "J_com");
    near(g.theta_gradient(q), m.theta_gradient(q), "theta'");
    EXPECT_NEAR(g.theta(q), m.theta(q), 1e-15);
    EXPECT_NEAR(g.kinetic_energy(q, dq), m.kinetic_energy(q, dq), tol * (1 + m.kinetic_energy(q, dq)));
    EXPECT_NEAR(g.potential_energy(q), m.potential_energy(q), tol * 300);
    const Points p = m.points(q);
    const auto gp = g.points(q);
    const Vec2 named[] = {p.stance_foot, p.stance_knee, p.hip, p.torso_top, p.swing_knee, p.swing_foot};
    for (int i = 0; i < 6; ++i) near(gp[i], named[i], "point");
    VecQ a, b;
    ASSERT_EQ(g.forward_dynamics(q, dq, u, a), Status::kOk);
    ASSERT_EQ(m.forward_dynamics(q, dq, u, b), Status::kOk);
    near(a, b, "ddq");
    near(g.stance_force(q, dq, a), m.stance_force(q, dq, b), "stance force");
    RobotModel<5>::Impact gi;
    ImpactResult mi;
    ASSERT_EQ(g.impact(q, dq, gi), Status::kOk);
    ASSERT_EQ(m.impact(q, dq, mi), Status::kOk);
    near(gi.dq_plus, mi.dq_plus, "dq+");
    near(gi.impulse, mi.impulse, "impulse");
    EXPECT_EQ(RobotModel<5>::relabel(q), Model::relabel(q));
  }
}

// With rotors (the reflected inertia on the joints' diagonal), both still agree.
TEST(RobotModel, FiveLinkWithRotorsEqualsRabbitsModel) {
  Parameters p = Parameters::rabbit();
  p.rotor_inertia = 1e-4;  // 0.25 kg m^2 reflected at a 50:1 gear
  const RobotModel<5> g(RobotDescription::from_parameters(p));
  const Model m(p);
  std::mt19937 rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    const VecQ q = random_vector<VecQ>(rng, 0.8), dq = random_vector<VecQ>(rng, 2.0);
    EXPECT_LE((g.mass_matrix(q) - m.mass_matrix(q)).norm(), 1e-12 * m.mass_matrix(q).norm());
    EXPECT_NEAR(g.angular_momentum(q, dq), m.angular_momentum(q, dq), 1e-12 * (1 + std::abs(m.angular_momentum(q, dq))));
    VecQ a, b;
    ASSERT_EQ(g.forward_dynamics(q, dq, VecU::Constant(5.0), a), Status::kOk);
    ASSERT_EQ(m.forward_dynamics(q, dq, VecU::Constant(5.0), b), Status::kOk);
    EXPECT_LE((a - b).norm(), 1e-11 * (1 + b.norm()));
  }
  EXPECT_NEAR(g.mass_matrix(VecQ::Zero())(0, 0) - RobotModel<5>(RobotDescription::from_parameters()).mass_matrix(VecQ::Zero())(0, 0),
              0.25, 1e-12);
}

template <class T>
class EveryRobot : public ::testing::Test {};
using Dofs = ::testing::Types<std::integral_constant<int, 3>, std::integral_constant<int, 5>,
                              std::integral_constant<int, 7>>;
TYPED_TEST_SUITE(EveryRobot, Dofs);

TYPED_TEST(EveryRobot, PassiveFlowConservesEnergyAndMdotMinus2CIsSkew) {
  constexpr int N = TypeParam::value;
  using M = RobotModel<N>;
  using Vec = typename M::Vec;
  const M model(RobotDescription::load(robot_file(Robot<N>::name)));
  std::mt19937 rng(N);
  for (int trial = 0; trial < 20; ++trial) {
    const typename M::Vec q = random_vector<typename M::Vec>(rng, 0.7), dq = random_vector<typename M::Vec>(rng, 2.0);
    // dM/dt along dq by central differences (M is a trigonometric polynomial: h = 1e-6 is ample).
    const double h = 1e-6;
    const typename M::Mat dM = (model.mass_matrix(q + h * dq) - model.mass_matrix(q - h * dq)) / (2 * h);
    const typename M::Mat N_ = dM - 2 * model.coriolis_matrix(q, dq);
    EXPECT_LE((N_ + N_.transpose()).norm(), 1e-7 * (1 + dM.norm())) << "N = " << N;
    // The partials against differences; M does not depend on the torso angle.
    std::array<typename M::Mat, N - 1> dMi;
    model.mass_matrix_partials(q, dMi);
    for (int i = 0; i < N; ++i) {
      const Vec e = Vec::Unit(i) * h;
      const typename M::Mat fd = (model.mass_matrix(q + e) - model.mass_matrix(q - e)) / (2 * h);
      EXPECT_LE((fd - (i < N - 1 ? dMi[i] : M::Mat::Zero())).norm(), 1e-7 * (1 + fd.norm())) << "dM/dq" << i;
    }
    EXPECT_LE((model.coriolis_matrix(q, dq) * dq - model.coriolis_vector(q, dq)).norm(), 1e-11 * (1 + dq.squaredNorm()));
    // G = dV/dq.
    typename M::Vec G;
    for (int i = 0; i < N; ++i) {
      const typename M::Vec e = M::Vec::Unit(i) * h;
      G[i] = (model.potential_energy(q + e) - model.potential_energy(q - e)) / (2 * h);
    }
    EXPECT_LE((G - model.gravity_vector(q)).norm(), 1e-6 * (1 + G.norm()));
    // dE/dt = dq' (M ddq + dM/dt dq / 2 + G) = 0 with u = 0.
    typename M::Vec ddq;
    ASSERT_EQ(model.forward_dynamics(q, dq, M::VecU::Zero(), ddq), Status::kOk);
    const double dE = dq.dot(model.mass_matrix(q) * ddq) + 0.5 * dq.dot(dM * dq) + model.gravity_vector(q).dot(dq);
    EXPECT_LE(std::abs(dE), 1e-6 * (1 + std::abs(model.energy(q, dq)))) << "N = " << N;
  }
  // 0.4 s of passive motion by RK4: the energy drifts by the integration error alone, so halving
  // the step divides the drift by about 2^4 (a model that did not conserve energy would drift by
  // the same amount at any step).
  const typename M::Vec q0 = random_vector<typename M::Vec>(rng, 0.3), dq0 = random_vector<typename M::Vec>(rng, 0.5);
  const double E0 = model.energy(q0, dq0);
  auto f = [&](const typename M::Vec& x, const typename M::Vec& v) {
    typename M::Vec a;
    EXPECT_EQ(model.forward_dynamics(x, v, M::VecU::Zero(), a), Status::kOk);
    return a;
  };
  auto drift = [&](int steps) {
    typename M::Vec q = q0, dq = dq0;
    const double dt = 0.4 / steps;
    for (int i = 0; i < steps; ++i) {
      const auto a1 = f(q, dq);
      const auto a2 = f(q + 0.5 * dt * dq, dq + 0.5 * dt * a1);
      const auto a3 = f(q + 0.5 * dt * (dq + 0.5 * dt * a1), dq + 0.5 * dt * a2);
      const auto a4 = f(q + dt * (dq + 0.5 * dt * a2), dq + dt * a3);
      q += dt * (dq + dt / 6 * (a1 + a2 + a3));
      dq += dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
    }
    return std::abs(model.energy(q, dq) - E0);
  };
  const double coarse = drift(800), fine = drift(1600);
  EXPECT_LT(fine, coarse / 10) << "N = " << N << ": drift " << coarse << " J at 0.5 ms, " << fine << " J at 0.25 ms";
  EXPECT_LT(fine, 1e-4 * (std::abs(E0) + model.description().total_mass() * 9.81));
}

TYPED_TEST(EveryRobot, ImpactConservesMomentumAboutTheStrikingFootAndStopsIt) {
  constexpr int N = TypeParam::value;
  using M = RobotModel<N>;
  const M model(RobotDescription::load(robot_file(Robot<N>::name)));
  const RobotDescription& d = model.description();
  // Masses and inertias in link (phi) order, as the description lists them.
  std::vector<Link> links;
  for (int p = d.leg_links() - 1; p >= 0; --p) links.push_back(d.stance_leg[p].link);
  links.push_back(d.torso);
  for (const LegSegment& s : d.swing_leg) links.push_back(s.link);
  std::mt19937 rng(10 + N);
  for (int trial = 0; trial < 20; ++trial) {
    const typename M::Vec q = random_vector<typename M::Vec>(rng, 0.6), dq = random_vector<typename M::Vec>(rng, 1.5);
    typename M::Impact r;
    ASSERT_EQ(model.impact(q, dq, r), Status::kOk);
    const typename M::Vec dq_after = M::relabel(r.dq_plus);  // in the pre-impact labels
    const Vec2 P = model.swing_foot(q);
    // Angular momentum about P: sum m (c - P) x c' + I phi', with c' = (CoM Jacobian) dq + the
    // stance foot's velocity (zero before, liftoff_velocity after).
    auto momentum = [&](const typename M::Vec& v, const Vec2& foot_velocity) {
      const double h = 1e-6;
      const auto c = model.link_coms(q), cp = model.link_coms(q + h * v), cm = model.link_coms(q - h * v);
      const typename M::Vec w = model.absolute_angles(v);
      double L = 0;
      for (int i = 0; i < N; ++i) {
        const Vec2 vel = (cp[i] - cm[i]) / (2 * h) + foot_velocity;
        const Vec2 r_ = c[i] - P;
        L += links[i].mass * (r_.y() * vel.x() - r_.x() * vel.y()) + links[i].inertia * w[i];
      }
      return L;
    };
    const double before = momentum(dq, Vec2::Zero()), after = momentum(dq_after, r.liftoff_velocity);
    EXPECT_NEAR(after, before, 1e-6 * (1 + std::abs(before))) << "N = " << N;
    // The striking foot stops: J dq+ + (velocity of the old stance foot) = 0.
    EXPECT_LE((model.swing_foot_jacobian(q) * dq_after + r.liftoff_velocity).norm(), 1e-10 * (1 + dq.norm()));
    // After relabelling the old stance foot is the swing foot, behind the new stance foot.
    EXPECT_LE((model.swing_foot(r.q_plus) + P).norm(), 1e-12);
    EXPECT_EQ(M::relabel(M::relabel(q)), q);
  }
}

TYPED_TEST(EveryRobot, PointsAndLinkComsSitOnTheirLinks) {
  constexpr int N = TypeParam::value;
  using M = RobotModel<N>;
  const M model(RobotDescription::load(robot_file(Robot<N>::name)));
  std::mt19937 rng(20 + N);
  const typename M::Vec q = random_vector<typename M::Vec>(rng, 0.6);
  const auto p = model.points(q);
  EXPECT_EQ(p[0], Vec2::Zero());
  EXPECT_LE((p[M::kLegLinks] - model.hip(q)).norm(), 1e-15);
  EXPECT_LE((p[M::kPoints - 1] - model.swing_foot(q)).norm(), 1e-15);
  const auto c = model.link_coms(q);
  Vec2 com = Vec2::Zero();
  double mass = 0;
  const RobotDescription& d = model.description();
  std::vector<Link> links;
  for (int i = d.leg_links() - 1; i >= 0; --i) links.push_back(d.stance_leg[i].link);
  links.push_back(d.torso);
  for (const LegSegment& s : d.swing_leg) links.push_back(s.link);
  for (int i = 0; i < N; ++i) {
    com += links[i].mass * c[i];
    mass += links[i].mass;
  }
  EXPECT_LE((com / mass - model.center_of_mass(q)).norm(), 1e-14);
  // Consecutive points along the chain are a link length apart (stance foot .. hip, hip .. foot).
  for (int i = 0; i < d.leg_links(); ++i) {
    const double up = (p[i + 1] - p[i]).norm();
    EXPECT_NEAR(up, d.stance_leg[d.leg_links() - 1 - i].link.length, 1e-14);
    const int s = i == 0 ? M::kLegLinks : M::kLegLinks + 1 + i;  // swing chain from the hip
    EXPECT_NEAR((p[M::kLegLinks + 2 + i] - p[s]).norm(), d.swing_leg[i].link.length, 1e-14);
  }
  EXPECT_NEAR((p[M::kLegLinks + 1] - p[M::kLegLinks]).norm(), d.torso.length, 1e-14);
}

TEST(RobotModel, FiveLinkPhFormEqualsRabbits) {
  const RobotModel<5> g(RobotDescription::load(robot_file("rabbit")));
  const Model m;
  std::mt19937 rng(55);
  for (int trial = 0; trial < 20; ++trial) {
    const VecQ q = random_vector<VecQ>(rng, 0.8), p = random_vector<VecQ>(rng, 2.0);
    RobotModel<5>::PhForm a;
    PhForm b;
    ASSERT_EQ(g.ph_form(q, p, a), Status::kOk);
    ASSERT_EQ(ph_form(m, q, p, b), Status::kOk);
    EXPECT_LE((a.T - b.T).norm(), 1e-12 * b.T.norm());
    EXPECT_LE((a.S - b.S).norm(), 1e-12 * (1 + b.S.norm()));
    EXPECT_LE((a.grad_V - b.grad_V).norm(), 1e-12 * (1 + b.grad_V.norm()));
    for (int i = 0; i < kActuated; ++i) EXPECT_LE((a.dT[i] - b.dT[i]).norm(), 1e-12 * (1 + b.dT[i].norm()));
  }
}

// The pH identities for every robot: T T' = M^-1, dT against differences, S skew, and the pH flow
// equal to the Lagrangian one (p = T^-1 dq carried along the motion of M ddq + h = B u). And
// ph_rate_at (what RobotLaw's IDA-PBC reads), which keeps the factors of S and dT/dt and forms no
// X_i: its S, S_aa x, S_au and dT/dt against this S and sum_i dT_i dq_i, which come from every X_i.
TYPED_TEST(EveryRobot, PortHamiltonianFormIsTheLagrangianFlow) {
  constexpr int N = TypeParam::value;
  using M = RobotModel<N>;
  using Vec = typename M::Vec;
  const M model(RobotDescription::load(robot_file(Robot<N>::name)));
  std::mt19937 rng(30 + N);
  for (int trial = 0; trial < 10; ++trial) {
    const Vec q = random_vector<Vec>(rng, 0.6), dq = random_vector<Vec>(rng, 1.5);
    const typename M::VecU u = random_vector<typename M::VecU>(rng, 20.0);
    Vec p;
    ASSERT_EQ(model.momenta(q, dq, p), Status::kOk);
    typename M::PhForm f;
    ASSERT_EQ(model.ph_form(q, p, f), Status::kOk);
    const typename M::Mat Minv = model.mass_matrix(q).inverse();
    EXPECT_LE((f.T * f.T.transpose() - Minv).norm(), 1e-12 * Minv.norm());
    EXPECT_LE((f.T.template triangularView<Eigen::StrictlyUpper>().toDenseMatrix()).norm(), 0.0);
    EXPECT_LE((f.S + f.S.transpose()).norm(), 1e-14 * (1 + f.S.norm()));
    const double h = 1e-6;
    for (int i = 0; i < N - 1; ++i) {
      typename M::Mat Tp, Tm;
      const Vec e = Vec::Unit(i) * h;
      ASSERT_EQ(inverse_cholesky_factor(model.mass_matrix(q + e), Tp), Status::kOk);
      ASSERT_EQ(inverse_cholesky_factor(model.mass_matrix(q - e), Tm), Status::kOk);
      EXPECT_LE(((Tp - Tm) / (2 * h) - f.dT[i]).norm(), 1e-7 * (1 + f.dT[i].norm())) << "dT/dq" << i;
    }
    Vec ddq, dq_ph, dp_ph;
    ASSERT_EQ(model.forward_dynamics(q, dq, u, ddq), Status::kOk);
    ASSERT_EQ(model.ph_dynamics(q, p, u, dq_ph, dp_ph), Status::kOk);
    EXPECT_LE((dq_ph - dq).norm(), 1e-12 * (1 + dq.norm()));
    Vec p_ahead, p_behind;
    ASSERT_EQ(model.momenta(q + h * dq, dq + h * ddq, p_ahead), Status::kOk);
    ASSERT_EQ(model.momenta(q - h * dq, dq - h * ddq, p_behind), Status::kOk);
    const Vec dp = (p_ahead - p_behind) / (2 * h);
    EXPECT_LE((dp_ph - dp).norm(), 1e-6 * (1 + dp.norm())) << "N = " << N;

    const BasicModelTerms<N> t = model.terms(q, dq, TermNeeds::kMass | TermNeeds::kSineWeights | TermNeeds::kGravity);
    BasicPhRate<N> rate;
    Vec p_rate;
    ASSERT_EQ(M::ph_rate_at(model, t, dq, rate, p_rate), Status::kOk);
    typename M::Mat dT_dt = M::Mat::Zero();
    for (int i = 0; i < N - 1; ++i) dT_dt += f.dT[i] * dq[i];
    EXPECT_LE((p_rate - p).norm(), 1e-13 * (1 + p.norm()));
    EXPECT_LE((rate.T - f.T).norm(), 1e-14 * f.T.norm());
    EXPECT_LE((rate.S() - f.S).norm(), 1e-12 * (1 + f.S.norm()));
    const VecN<N - 1> x = dq.template head<N - 1>();
    EXPECT_LE((rate.S_aa_times(x) - f.S.template topLeftCorner<N - 1, N - 1>() * x).norm(),
              1e-12 * (1 + f.S.norm()) * (1 + x.norm()));
    EXPECT_LE((rate.S_au() - f.S.template topRightCorner<N - 1, 1>()).norm(), 1e-12 * (1 + f.S.norm()));
    EXPECT_LE((rate.template dT_dt_times<N - 1>(x) - dT_dt.template topLeftCorner<N - 1, N - 1>() * x).norm(),
              1e-12 * (1 + dT_dt.norm()) * (1 + x.norm()));
    EXPECT_LE((rate.dT_dt() - dT_dt).norm(), 1e-12 * (1 + dT_dt.norm()));
    EXPECT_LE((rate.grad_V - f.grad_V).norm(), 1e-12 * (1 + f.grad_V.norm()));
  }
}

// ---- the laws on any robot -----------------------------------------------------------------

namespace {
const char* const kLaws[] = {"ida-pbc", "pbc", "io-lin", "pd"};

// A random set of valid constraints for N coordinates: alpha_0 the relabelled alpha_6.
template <int N>
BasicVirtualConstraints<N> random_constraints(std::mt19937& rng) {
  BasicVirtualConstraints<N> c;
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  for (int i = 0; i < N - 1; ++i)
    for (int k = 1; k <= kBezierDegree; ++k) c.alpha(i, k) = u(rng);
  c.alpha.col(0) = relabel_actuated<N - 1>(c.alpha.col(kBezierDegree));
  c.theta_plus = -0.25;
  c.theta_minus = 0.25;
  return c;
}
}  // namespace

// RobotLaw<5> on RABBIT's file and the shipped gait gives the torques of RABBIT's controllers.
TEST(RobotLaw, FiveLinkLawsGiveRabbitsTorques) {
  const Gait& gait = test::gait();
  const RobotModel<5> robot(RobotDescription::from_parameters(gait.parameters));
  const Model model(gait.parameters);
  std::mt19937 rng(77);
  for (const char* law : kLaws) {
    const Gains k = controller_gains(law, gait);
    const std::string g1 = std::string(law) == "ida-pbc" ? "R1" : "Kp", g2 = std::string(law) == "ida-pbc" ? "R2" : "Kd";
    const RobotLaw<5> generic(robot, gait, law, k.at(g1), k.at(g2));
    const auto rabbit = make_controller(law, model, gait);
    EXPECT_STREQ(generic.name(), rabbit->name());
    for (int trial = 0; trial < 10; ++trial) {
      const State x = orbit_state(model, gait, gait.theta_plus + (trial + 0.5) * 0.05);
      const VecQ q = x.q + random_vector<VecQ>(rng, 0.02), dq = x.dq + random_vector<VecQ>(rng, 0.2);
      RobotLaw<5>::Output a;
      ControlOutput b;
      ASSERT_EQ(generic.compute(q, dq, a), Status::kOk) << law;
      ASSERT_EQ(rabbit->compute(q, dq, b), Status::kOk) << law;
      EXPECT_LE((a.u - b.u).norm(), 1e-9 * (1 + b.u.norm())) << law << " at trial " << trial;
      EXPECT_NEAR(a.lyapunov, b.lyapunov, 1e-9 * (1 + b.lyapunov)) << law;
    }
  }
}

TEST(RobotLaw, BadSetUpIsRefusedByName) {
  const RobotModel<3> robot(RobotDescription::load(robot_file("three_link")));
  std::mt19937 rng(3);
  const auto c = random_constraints<3>(rng);
  const MatN<2> I = MatN<2>::Identity();
  auto message = [&](auto&& make) -> std::string {
    try {
      make();
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message([&] { RobotLaw<3>(robot, c, "lqr", I, I); }).find("unknown control law 'lqr'"), std::string::npos);
  EXPECT_NE(message([&] { RobotLaw<3>(robot, c, "pbc", -I, I); }).find("gain Kp is invalid"), std::string::npos);
  auto bad = c;
  bad.alpha(0, 0) += 0.1;
  EXPECT_NE(message([&] { RobotLaw<3>(robot, bad, "ida-pbc", I, I); }).find("relabelled"), std::string::npos);
  const RobotLaw<3> law(robot, c, "ida-pbc", I, I);
  RobotLaw<3>::Output out;
  EXPECT_EQ(law.compute(RobotLaw<3>::Vec::Constant(NAN), RobotLaw<3>::Vec::Zero(), out), Status::kNotFinite);
}

// The closed-loop identities of every law, for every robot, under continuous control with the
// nominal model: dH_d/dt = -w1' R1 w1 - w2' R2 w2 (IDA-PBC), dV/dt = -dy' Kd dy ([6]),
// ddy = -Kp y - Kd dy (IO-lin), measured by central differences along the closed-loop flow.
TYPED_TEST(EveryRobot, ClosedLoopIdentitiesOfEveryLaw) {
  constexpr int N = TypeParam::value;
  using M = RobotModel<N>;
  using Vec = typename M::Vec;
  const M model(RobotDescription::load(robot_file(Robot<N>::name)));
  std::mt19937 rng(40 + N);
  const auto c = random_constraints<N>(rng);
  MatN<N - 1> K1 = MatN<N - 1>::Identity() * 30.0, K2 = MatN<N - 1>::Identity() * 10.0;
  K1(0, 1) = K1(1, 0) = 2.0;  // not diagonal
  for (const char* name : {"ida-pbc", "pbc", "io-lin"}) {
    const RobotLaw<N> law(model, c, name, K1, K2);
    // The state's derivative under the law, and a quantity's rate along it.
    auto flow = [&](const Vec& q, const Vec& dq, Vec& ddq) {
      typename RobotLaw<N>::Output o;
      EXPECT_EQ(law.compute(q, dq, o), Status::kOk);
      EXPECT_EQ(model.forward_dynamics(q, dq, o.u, ddq), Status::kOk);
      return o;
    };
    for (int trial = 0; trial < 6; ++trial) {
      const Vec q = random_vector<Vec>(rng, 0.3), dq = random_vector<Vec>(rng, 1.0);
      Vec ddq;
      const typename RobotLaw<N>::Output out = flow(q, dq, ddq);
      const double h = 1e-6;
      Vec dummy;
      const auto ahead = flow(q + h * dq, dq + h * ddq, dummy), behind = flow(q - h * dq, dq - h * ddq, dummy);
      if (std::string(name) == "io-lin") {
        const VecN<N - 1> ddy = (ahead.dy - behind.dy) / (2 * h), expected = -K1 * out.y - K2 * out.dy;
        EXPECT_LE((ddy - expected).norm(), 1e-5 * (1 + expected.norm())) << name << ", N = " << N;
      } else {
        const double rate = (ahead.lyapunov - behind.lyapunov) / (2 * h);
        EXPECT_NEAR(rate, out.lyapunov_rate, 1e-5 * (1 + std::abs(out.lyapunov_rate))) << name << ", N = " << N;
        EXPECT_LT(out.lyapunov_rate, 0.0) << name;
      }
    }
  }
}
