// Swing-phase model: structural properties of M, C, G and analytic derivatives against finite
// differences, plus an independent recomputation of the energy from the link velocities.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>

#include "test_util.hpp"

namespace bipedpbc {
namespace {

using test::derivative;
using test::error;
using test::kFdTol;
using test::Random;

constexpr int kSamples = 20;

TEST(Model, MassMatrixIsSymmetricPositiveDefiniteAndIndependentOfQ5) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    Vec5 q = rng.vec5(-1.5, 1.5);
    const Mat5 M = model.mass_matrix(q);
    EXPECT_LT((M - M.transpose()).norm(), 1e-12 * M.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat5>(M).eigenvalues().minCoeff(), 0.0);
    q[4] += rng.uniform(-3, 3);
    EXPECT_LT(error(model.mass_matrix(q), M), 1e-12);
  }
}

TEST(Model, MassMatrixPartialsMatchFiniteDifferences) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-1.5, 1.5);
    std::array<Mat5, 4> dM;
    model.mass_matrix_partials(q, dM);
    for (int i = 0; i < 4; ++i) {
      const Mat5 fd = derivative([&](double t) { return model.mass_matrix(q + t * Vec5::Unit(i)); });
      EXPECT_LT(error(dM[i], fd), kFdTol) << "dM/dq" << i + 1;
    }
  }
}

TEST(Model, MdotMinusTwoCIsSkewAndCdqIsTheCoriolisVector) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-1.5, 1.5), dq = rng.vec5(-3, 3);
    const Mat5 Mdot = derivative([&](double t) { return model.mass_matrix(q + t * dq); });
    const Mat5 C = model.coriolis_matrix(q, dq);
    const Mat5 N = Mdot - 2 * C;
    EXPECT_LT((N + N.transpose()).norm() / Mdot.norm(), kFdTol);
    const Vec5 c = model.coriolis_vector(q, dq);
    EXPECT_LT(error(c, C * dq), 1e-12);
    // Skew-symmetry alone does not pin C dq; the Euler-Lagrange equations do:
    // c = Mdot dq - 1/2 d/dq (dq' M dq).
    Vec5 lagrange = Mdot * dq;
    for (int j = 0; j < 5; ++j)
      lagrange[j] -= derivative([&](double t) { return model.kinetic_energy(q + t * Vec5::Unit(j), dq); });
    EXPECT_LT(error(c, lagrange), kFdTol);
  }
}

// d/dt along the motion that leaves (q, dq) with acceleration a under u held: of ddq, or of the
// jerk. Central differences with h = 2e-6: the accelerations of the random states below change
// fast, and at the default 1e-5 the h^2 truncation reaches 1e-7 relative.
Vec5 rate_along_motion(const Model& model, const Vec5& q, const Vec5& dq, const Vec5& a, const Vec4& u,
                       bool of_jerk) {
  return derivative(
      [&](double s) {
        Vec5 ddq, dddq;
        EXPECT_EQ(model.jerk(q + s * dq, dq + s * a, u, ddq, dddq), Status::kOk);
        return of_jerk ? dddq : ddq;
      },
      2e-6);
}

TEST(Model, JerkMatchesFiniteDifferencesAlongTheFlow) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-1.5, 1.5), dq = rng.vec5(-3, 3);
    const Vec4 u = rng.vec4(-50, 50);
    Vec5 ddq, dddq, a;
    ASSERT_EQ(model.jerk(q, dq, u, ddq, dddq), Status::kOk);
    ASSERT_EQ(model.forward_dynamics(q, dq, u, a), Status::kOk);
    EXPECT_EQ(ddq, a);
    EXPECT_LT(error(dddq, rate_along_motion(model, q, dq, a, u, false)), kFdTol);
  }
}

TEST(Model, TorqueStepJumpsMatchTheTwoMotionsThatLeaveTheState) {
  // After a torque step at x = (q, dq) the motion under u_after replaces the one under u_before.
  // x' jumps by f(x, u_after) - f(x, u_before); x'' and x''' by the differences of d/dt and
  // d2/dt2 of f along the two motions: the jerks (tested above) and central differences of them.
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-1.5, 1.5), dq = rng.vec5(-3, 3);
    const Vec4 u_before = rng.vec4(-50, 50), u_after = rng.vec4(-50, 50);
    const Model::TorqueStep step = model.torque_step(q, dq, u_before, u_after);
    ASSERT_EQ(step.status, Status::kOk);
    Vec5 a_after, a_before, j_after, j_before;
    Vec2 force;
    ASSERT_EQ(model.forward_dynamics(q, dq, u_after, a_after, force), Status::kOk);
    ASSERT_EQ(model.jerk(q, dq, u_after, a_after, j_after), Status::kOk);
    ASSERT_EQ(model.jerk(q, dq, u_before, a_before, j_before), Status::kOk);
    EXPECT_EQ(step.ddq, a_after);
    EXPECT_EQ(step.stance_force, force);
    Vec10 d1, d2;
    d1 << Vec5::Zero(), a_after - a_before;
    d2 << a_after - a_before, j_after - j_before;
    EXPECT_LT(error(step.d1, d1), 1e-12);
    EXPECT_LT(error(step.d2, d2), 1e-12);
    Vec10 d3;
    d3 << j_after - j_before, rate_along_motion(model, q, dq, a_after, u_after, true) -
                                  rate_along_motion(model, q, dq, a_before, u_before, true);
    // torque_step differences forward with a step of ~sqrt(eps): its truncation error reaches
    // 3.6e-6 relative for these fast random states (this central difference agrees with itself
    // at a quarter of its step to 1e-8). Its rounding error, ~eps |jerk| / h, does not shrink
    // with du: ~1e-3 in D3, which over a 1 ms interval moves the offset by ~1e-13.
    EXPECT_LT(error(step.d3, d3), 1e-5);
    EXPECT_GT(step.d3.tail<5>().norm(), 1.0);  // a meaningful scale for the comparison
  }
}

TEST(Model, TorqueStepFromRestIsFinite) {
  // At rest, balanced (centre of mass over the stance foot) and held by the gravity torques, the
  // motion after the step stays at rest (ddq = 0): the difference step must come from the motion
  // before it, or it overflows.
  const Model model;
  Vec5 q = (Vec5() << 0.3, -0.2, 0.4, 0.6, 0.1).finished();
  for (int i = 0; i < 20; ++i) q[4] -= model.center_of_mass(q).x() / model.center_of_mass(q).y();
  ASSERT_LT(std::abs(model.center_of_mass(q).x()), 1e-15);
  const Vec5 dq = Vec5::Zero();
  const Vec4 u_after = model.gravity_vector(q).head<4>(), u_before = u_after + Vec4(6, -3, 2, 1);
  const Model::TorqueStep step = model.torque_step(q, dq, u_before, u_after);
  ASSERT_EQ(step.status, Status::kOk);
  EXPECT_LT(step.ddq.norm(), 1e-12);
  Vec5 a_before, j_before, a_after, j_after;
  ASSERT_EQ(model.jerk(q, dq, u_before, a_before, j_before), Status::kOk);
  ASSERT_EQ(model.jerk(q, dq, u_after, a_after, j_after), Status::kOk);
  Vec10 d3;
  d3 << j_after - j_before, rate_along_motion(model, q, dq, a_after, u_after, true) -
                                rate_along_motion(model, q, dq, a_before, u_before, true);
  EXPECT_LT(error(step.d3, d3), 1e-5);
  EXPECT_GT(step.d3.norm(), 1.0);
  // No step at all: nothing jumps, and nothing is divided by zero.
  const Model::TorqueStep none = model.torque_step(q, dq, u_after, u_after);
  ASSERT_EQ(none.status, Status::kOk);
  EXPECT_LT(none.d1.norm() + none.d2.norm() + none.d3.norm(), 1e-12);
}

TEST(Model, ForwardDynamicsWithTheStanceForceIsBothCallsInOne) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-1.5, 1.5), dq = rng.vec5(-3, 3);
    const Vec4 u = rng.vec4(-50, 50);
    Vec5 a, b;
    Vec2 force;
    ASSERT_EQ(model.forward_dynamics(q, dq, u, a), Status::kOk);
    ASSERT_EQ(model.forward_dynamics(q, dq, u, b, force), Status::kOk);
    EXPECT_EQ(a, b);
    EXPECT_LT(error(force, model.stance_force(q, dq, a)), 1e-14);
    // The force is m (c'' + g e_z), c'' the CoM acceleration along the motion.
    const Vec2 com_acc = derivative(
        [&](double s) { return Vec2(model.center_of_mass_jacobian(q + s * dq) * (dq + s * a)); });
    const Vec2 weight(0.0, model.parameters().total_mass() * model.parameters().gravity);
    EXPECT_LT(error(force, model.parameters().total_mass() * com_acc + weight), kFdTol);
  }
}

TEST(Model, GravityVectorIsTheGradientOfThePotential) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-3, 3);
    Vec5 fd;
    for (int j = 0; j < 5; ++j)
      fd[j] = derivative([&](double t) { return model.potential_energy(q + t * Vec5::Unit(j)); });
    EXPECT_LT(error(model.gravity_vector(q), fd), kFdTol);
  }
}

TEST(Model, PointJacobiansMatchFiniteDifferences) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-3, 3), dq = rng.vec5(-3, 3);
    const Mat25 Jf = model.swing_foot_jacobian(q), Jc = model.center_of_mass_jacobian(q);
    for (int j = 0; j < 5; ++j) {
      const Vec5 e = Vec5::Unit(j);
      EXPECT_LT(error(Jf.col(j), derivative([&](double t) { return model.swing_foot(q + t * e); })), kFdTol);
      EXPECT_LT(error(Jc.col(j), derivative([&](double t) { return model.center_of_mass(q + t * e); })), kFdTol);
    }
    EXPECT_LT(error(model.swing_foot_velocity(q, dq), Jf * dq), 1e-12);
  }
}

TEST(Model, ThetaIsQ5PlusAStanceLegAngle) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-0.8, 0.8);
    Vec5 fd;
    for (int j = 0; j < 5; ++j)
      fd[j] = derivative([&](double t) { return model.theta(q + t * Vec5::Unit(j)); });
    const Vec5 grad = model.theta_gradient(q);
    EXPECT_LT(error(grad, fd), kFdTol);
    EXPECT_NEAR(grad[4], 1.0, 1e-12);
    // theta - q5 = beta(q1, q3): unchanged by the swing leg and by q5.
    Vec5 q2 = q;
    q2[1] += 0.7;
    q2[3] -= 0.4;
    q2[4] += 0.3;
    EXPECT_NEAR(model.theta(q2) - q2[4], model.theta(q) - q[4], 1e-12);
    // Sign convention: positive when the hip is ahead of the stance foot.
    EXPECT_EQ(model.theta(q) > 0, model.hip(q).x() > 0);
  }
}

// CoMs of the five links rebuilt from the named points and the parameters, in the order of the
// absolute angles (stance tibia, stance femur, torso, swing femur, swing tibia).
std::array<Vec2, 5> link_coms(const Model& model, const Vec5& q) {
  const Parameters& p = model.parameters();
  const Points pt = model.points(q);
  auto along = [](const Vec2& from, const Vec2& to, double d) {
    return Vec2(from + d * (to - from).normalized());
  };
  return {along(pt.stance_knee, pt.stance_foot, p.tibia.com),
          along(pt.hip, pt.stance_knee, p.femur.com), along(pt.hip, pt.torso_top, p.torso.com),
          along(pt.hip, pt.swing_knee, p.femur.com),
          along(pt.swing_knee, pt.swing_foot, p.tibia.com)};
}

TEST(Model, EnergyMomentumAndComAgreeWithTheLinkVelocities) {
  // An independent derivation of M: sum over links of translational + rotational energy.
  const Model model;
  const Parameters& p = model.parameters();
  const std::array<double, 5> m{p.tibia.mass, p.femur.mass, p.torso.mass, p.femur.mass, p.tibia.mass};
  const std::array<double, 5> I{p.tibia.inertia, p.femur.inertia, p.torso.inertia, p.femur.inertia,
                                p.tibia.inertia};
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-1.5, 1.5), dq = rng.vec5(-3, 3);
    const std::array<Vec2, 5> c = link_coms(model, q);
    const Vec5 dphi = model.absolute_angles(dq);
    double ke = 0, sigma = 0, pe = 0;
    Vec2 com = Vec2::Zero();
    for (int k = 0; k < 5; ++k) {
      // |dq| is large here, so a smaller step keeps the h^2 |dq|^3 truncation error down.
      const Vec2 v = derivative([&](double t) { return link_coms(model, q + t * dq)[k]; }, 1e-6);
      ke += 0.5 * m[k] * v.squaredNorm() + 0.5 * I[k] * dphi[k] * dphi[k];
      // about the origin, positive toward +x from +z (the sense of increasing angles)
      sigma += m[k] * (c[k].y() * v.x() - c[k].x() * v.y()) + I[k] * dphi[k];
      pe += m[k] * p.gravity * c[k].y();
      com += m[k] * c[k];
    }
    EXPECT_NEAR(model.kinetic_energy(q, dq), ke, kFdTol * std::max(1.0, ke));
    EXPECT_NEAR(model.angular_momentum(q, dq), sigma, kFdTol * std::max(1.0, std::abs(sigma)));
    EXPECT_NEAR(model.angular_momentum(q, dq), (model.mass_matrix(q) * dq)(4), 1e-12 * std::abs(sigma) + 1e-12);
    EXPECT_NEAR(model.potential_energy(q), pe, 1e-10 * std::abs(pe));
    EXPECT_LT(error(model.center_of_mass(q), Vec2(com / p.total_mass())), 1e-12);
  }
}

TEST(Model, PointsPreserveLinkLengthsAndAngles) {
  const Model model;
  const Parameters& p = model.parameters();
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-3, 3);
    const Points pt = model.points(q);
    EXPECT_EQ(pt.stance_foot, Vec2::Zero());
    EXPECT_NEAR((pt.stance_knee - pt.stance_foot).norm(), p.tibia.length, 1e-12);
    EXPECT_NEAR((pt.hip - pt.stance_knee).norm(), p.femur.length, 1e-12);
    EXPECT_NEAR((pt.torso_top - pt.hip).norm(), p.torso.length, 1e-12);
    EXPECT_NEAR((pt.swing_knee - pt.hip).norm(), p.femur.length, 1e-12);
    EXPECT_NEAR((pt.swing_foot - pt.swing_knee).norm(), p.tibia.length, 1e-12);
    EXPECT_LT(error(pt.hip, model.hip(q)), 1e-14);
    EXPECT_LT(error(pt.swing_foot, model.swing_foot(q)), 1e-14);
    // q5 is the absolute torso angle from the upward vertical, positive toward +x.
    const Vec2 torso = (pt.torso_top - pt.hip) / p.torso.length;
    EXPECT_LT(error(torso, Vec2(std::sin(q[4]), std::cos(q[4]))), 1e-12);
  }
  // Knee flexion (q3 > 0) brings the stance knee forward of the foot-hip line (the physical bend).
  Vec5 q = Vec5::Zero();
  q[2] = 0.4;
  EXPECT_GT(model.points(q).stance_knee.x(), model.hip(q).x() / 2);
}

TEST(Model, RotorInertiaIsReflectedOnTheActuatedJoints) {
  Parameters p = Parameters::rabbit();
  p.rotor_inertia = 0.000332;
  const Model with_rotors(p), without;
  const Vec5 q = Random().vec5(-1, 1);
  Vec5 expected = Vec5::Constant(0.000332 * 50 * 50);
  expected[4] = 0;  // no rotor on the unactuated torso angle
  const Mat5 diff = with_rotors.mass_matrix(q) - without.mass_matrix(q);
  EXPECT_LT(error(diff, Mat5(expected.asDiagonal())), 1e-12);
}

}  // namespace
}  // namespace bipedpbc
