// Swing-phase model: structural properties of M, C, G and analytic derivatives against finite
// differences, plus an independent recomputation of the energy from the link velocities, and the
// small factorizations of the hot paths against Eigen.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <cstdint>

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
    VecQ q = rng.vec_q(-1.5, 1.5);
    const MatQ M = model.mass_matrix(q);
    EXPECT_LT((M - M.transpose()).norm(), 1e-12 * M.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatQ>(M).eigenvalues().minCoeff(), 0.0);
    q[kUnactuated] += rng.uniform(-3, 3);
    EXPECT_LT(error(model.mass_matrix(q), M), 1e-12);
  }
}

TEST(Model, MassMatrixPartialsMatchFiniteDifferences) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5);
    std::array<MatQ, kActuated> dM;
    model.mass_matrix_partials(q, dM);
    for (int i = 0; i < kActuated; ++i) {
      const MatQ fd = derivative([&](double t) { return model.mass_matrix(q + t * VecQ::Unit(i)); });
      EXPECT_LT(error(dM[i], fd), kFdTol) << "dM/dq" << i + 1;
    }
  }
}

TEST(Model, MdotMinusTwoCIsSkewAndCdqIsTheCoriolisVector) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5), dq = rng.vec_q(-3, 3);
    const MatQ Mdot = derivative([&](double t) { return model.mass_matrix(q + t * dq); });
    const MatQ C = model.coriolis_matrix(q, dq);
    const MatQ N = Mdot - 2 * C;
    EXPECT_LT((N + N.transpose()).norm() / Mdot.norm(), kFdTol);
    const VecQ c = model.coriolis_vector(q, dq);
    EXPECT_LT(error(c, C * dq), 1e-12);
    // Skew-symmetry alone does not pin C dq; the Euler-Lagrange equations do:
    // c = Mdot dq - 1/2 d/dq (dq' M dq).
    VecQ lagrange = Mdot * dq;
    for (int j = 0; j < kDof; ++j)
      lagrange[j] -= derivative([&](double t) { return model.kinetic_energy(q + t * VecQ::Unit(j), dq); });
    EXPECT_LT(error(c, lagrange), kFdTol);
  }
}

// d/dt along the motion that leaves (q, dq) with acceleration a under u held: of ddq, or of the
// jerk. Central differences with h = 2e-6: the accelerations of the random states below change
// fast, and at the default 1e-5 the h^2 truncation reaches 1e-7 relative.
VecQ rate_along_motion(const Model& model, const VecQ& q, const VecQ& dq, const VecQ& a, const VecU& u,
                       bool of_jerk) {
  return derivative(
      [&](double s) {
        VecQ ddq, dddq;
        EXPECT_EQ(model.jerk(q + s * dq, dq + s * a, u, ddq, dddq), Status::kOk);
        return of_jerk ? dddq : ddq;
      },
      2e-6);
}

TEST(Model, JerkMatchesFiniteDifferencesAlongTheFlow) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5), dq = rng.vec_q(-3, 3);
    const VecU u = rng.vec_u(-50, 50);
    VecQ ddq, dddq, a;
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
    const VecQ q = rng.vec_q(-1.5, 1.5), dq = rng.vec_q(-3, 3);
    const VecU u_before = rng.vec_u(-50, 50), u_after = rng.vec_u(-50, 50);
    Model::TorqueStep step;
    ASSERT_EQ(model.torque_step(q, dq, u_before, u_after, step), Status::kOk);
    VecQ a_after, a_before, j_after, j_before;
    Vec2 force;
    ASSERT_EQ(model.forward_dynamics(q, dq, u_after, a_after, force), Status::kOk);
    ASSERT_EQ(model.jerk(q, dq, u_after, a_after, j_after), Status::kOk);
    ASSERT_EQ(model.jerk(q, dq, u_before, a_before, j_before), Status::kOk);
    EXPECT_EQ(step.ddq, a_after);
    EXPECT_EQ(step.stance_force, force);
    VecX d1, d2;
    d1 << VecQ::Zero(), a_after - a_before;
    d2 << a_after - a_before, j_after - j_before;
    EXPECT_LT(error(step.d1, d1), 1e-12);
    EXPECT_LT(error(step.d2, d2), 1e-12);
    VecX d3;
    d3 << j_after - j_before, rate_along_motion(model, q, dq, a_after, u_after, true) -
                                  rate_along_motion(model, q, dq, a_before, u_before, true);
    // torque_step's jump of x''' is exact: the difference is the central difference's own error.
    EXPECT_LT(error(step.d3, d3), kFdTol);
    EXPECT_GT(step.d3.tail<kDof>().norm(), 1.0);  // a meaningful scale for the comparison
  }
}

TEST(Model, TorqueStepFromRestIsFinite) {
  // At rest, balanced (centre of mass over the stance foot) and held by the gravity torques, the
  // motion after the step stays at rest (ddq = 0): the jumps are those of the motion before it.
  const Model model;
  VecQ q = (VecQ() << 0.3, -0.2, 0.4, 0.6, 0.1).finished();
  for (int i = 0; i < 20; ++i) q[kUnactuated] -= model.center_of_mass(q).x() / model.center_of_mass(q).y();
  ASSERT_LT(std::abs(model.center_of_mass(q).x()), 1e-15);
  const VecQ dq = VecQ::Zero();
  const VecU u_after = model.gravity_vector(q).head<kActuated>(), u_before = u_after + VecU(6, -3, 2, 1);
  Model::TorqueStep step;
  ASSERT_EQ(model.torque_step(q, dq, u_before, u_after, step), Status::kOk);
  EXPECT_LT(step.ddq.norm(), 1e-12);
  VecQ a_before, j_before, a_after, j_after;
  ASSERT_EQ(model.jerk(q, dq, u_before, a_before, j_before), Status::kOk);
  ASSERT_EQ(model.jerk(q, dq, u_after, a_after, j_after), Status::kOk);
  VecX d3;
  d3 << j_after - j_before, rate_along_motion(model, q, dq, a_after, u_after, true) -
                                rate_along_motion(model, q, dq, a_before, u_before, true);
  EXPECT_LT(error(step.d3, d3), kFdTol);
  EXPECT_GT(step.d3.norm(), 1.0);
  // No step at all: nothing jumps, and nothing is divided by zero.
  Model::TorqueStep none;
  ASSERT_EQ(model.torque_step(q, dq, u_after, u_after, none), Status::kOk);
  EXPECT_LT(none.d1.norm() + none.d2.norm() + none.d3.norm(), 1e-12);
}

TEST(Model, ForwardDynamicsWithTheStanceForceIsBothCallsInOne) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5), dq = rng.vec_q(-3, 3);
    const VecU u = rng.vec_u(-50, 50);
    VecQ a, b;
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


TEST(Model, CompletedTermsAreTheTermsOfOneCallBitForBit) {
  // The simulator keeps the root function's terms and completes them at the sample: what it gets
  // must be what one call asking for everything computes.
  using T = ModelTerms;
  const Model model;
  Random rng;
  const unsigned haves[] = {0u, T::kMass, T::kBias, T::kSineWeights, T::kBias | T::kMassFactor | T::kSineWeights};
  const unsigned all = T::kTheta | T::kBias | T::kMassFactor | T::kMassRate | T::kSineWeights | T::kGravity;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5), dq = rng.vec_q(-3, 3);
    const T one = model.terms(q, dq, all);
    ASSERT_TRUE(one.mass_factored);
    for (const unsigned have : haves) {
      T m = model.terms(q, dq, have);
      model.complete_terms(m, dq, have, all);
      EXPECT_EQ(m.theta, one.theta) << have;
      EXPECT_EQ(m.dtheta, one.dtheta) << have;
      EXPECT_EQ(m.theta_grad, one.theta_grad) << have;
      EXPECT_EQ(m.theta_curvature, one.theta_curvature) << have;
      EXPECT_EQ(m.bias, one.bias) << have;
      EXPECT_EQ(m.gravity, one.gravity) << have;
      EXPECT_EQ(m.M, one.M) << have;
      EXPECT_EQ(m.dM, one.dM) << have;
      EXPECT_EQ(m.Sd, one.Sd) << have;
      ASSERT_TRUE(m.mass_factored) << have;
      EXPECT_EQ(m.mass_factor.inv_d, one.mass_factor.inv_d) << have;
      for (int i = 0; i < kDof; ++i)
        for (int j = 0; j < i; ++j) EXPECT_EQ(m.mass_factor.L(i, j), one.mass_factor.L(i, j)) << have;
    }
    // The acceleration from the terms is forward_dynamics'.
    const VecU u = rng.vec_u(-50, 50);
    VecQ ddq;
    ASSERT_EQ(model.forward_dynamics(q, dq, u, ddq), Status::kOk);
    EXPECT_EQ(Model::acceleration_at(one, u), ddq);
  }
}
TEST(Model, GravityVectorIsTheGradientOfThePotential) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-3, 3);
    VecQ fd;
    for (int j = 0; j < kDof; ++j)
      fd[j] = derivative([&](double t) { return model.potential_energy(q + t * VecQ::Unit(j)); });
    EXPECT_LT(error(model.gravity_vector(q), fd), kFdTol);
  }
}

TEST(Model, PointJacobiansMatchFiniteDifferences) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-3, 3), dq = rng.vec_q(-3, 3);
    const Mat2Q Jf = model.swing_foot_jacobian(q), Jc = model.center_of_mass_jacobian(q);
    for (int j = 0; j < kDof; ++j) {
      const VecQ e = VecQ::Unit(j);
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
    const VecQ q = rng.vec_q(-0.8, 0.8);
    VecQ fd;
    for (int j = 0; j < kDof; ++j)
      fd[j] = derivative([&](double t) { return model.theta(q + t * VecQ::Unit(j)); });
    const VecQ grad = model.theta_gradient(q);
    EXPECT_LT(error(grad, fd), kFdTol);
    EXPECT_NEAR(grad[kUnactuated], 1.0, 1e-12);
    // theta - q5 = beta(q1, q3): unchanged by the swing leg and by q5.
    VecQ q2 = q;
    q2[1] += 0.7;
    q2[3] -= 0.4;
    q2[kUnactuated] += 0.3;
    EXPECT_NEAR(model.theta(q2) - q2[kUnactuated], model.theta(q) - q[kUnactuated], 1e-12);
    // Sign convention: positive when the hip is ahead of the stance foot.
    EXPECT_EQ(model.theta(q) > 0, model.hip(q).x() > 0);
  }
}

// CoMs of the five links rebuilt from the named points and the parameters, in the order of the
// absolute angles (stance tibia, stance femur, torso, swing femur, swing tibia).
std::array<Vec2, kDof> link_coms(const Model& model, const VecQ& q) {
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
  const std::array<double, kDof> m{p.tibia.mass, p.femur.mass, p.torso.mass, p.femur.mass, p.tibia.mass};
  const std::array<double, kDof> I{p.tibia.inertia, p.femur.inertia, p.torso.inertia, p.femur.inertia,
                                p.tibia.inertia};
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5), dq = rng.vec_q(-3, 3);
    const std::array<Vec2, kDof> c = link_coms(model, q);
    const VecQ dphi = model.absolute_angles(dq);
    double ke = 0, sigma = 0, pe = 0;
    Vec2 com = Vec2::Zero();
    for (int k = 0; k < kDof; ++k) {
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
    EXPECT_NEAR(model.angular_momentum(q, dq), (model.mass_matrix(q) * dq)(kUnactuated), 1e-12 * std::abs(sigma) + 1e-12);
    EXPECT_NEAR(model.potential_energy(q), pe, 1e-10 * std::abs(pe));
    EXPECT_LT(error(model.center_of_mass(q), Vec2(com / p.total_mass())), 1e-12);
  }
}

TEST(Model, PointsPreserveLinkLengthsAndAngles) {
  const Model model;
  const Parameters& p = model.parameters();
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-3, 3);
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
    EXPECT_LT(error(torso, Vec2(std::sin(q[kUnactuated]), std::cos(q[kUnactuated]))), 1e-12);
  }
  // Knee flexion (q3 > 0) brings the stance knee forward of the foot-hip line (the physical bend).
  VecQ q = VecQ::Zero();
  q[2] = 0.4;
  EXPECT_GT(model.points(q).stance_knee.x(), model.hip(q).x() / 2);
}

TEST(Model, RotorInertiaIsReflectedOnTheActuatedJoints) {
  Parameters p = Parameters::rabbit();
  p.rotor_inertia = 0.000332;
  const Model with_rotors(p), without;
  const VecQ q = Random().vec_q(-1, 1);
  VecQ expected = VecQ::Constant(0.000332 * 50 * 50);
  expected[kUnactuated] = 0;  // no rotor on the unactuated torso angle
  const MatQ diff = with_rotors.mass_matrix(q) - without.mass_matrix(q);
  EXPECT_LT(error(diff, MatQ(expected.asDiagonal())), 1e-12);
}

// The hand-written factorizations of factorizations.hpp (M's L D L', T with M^{-1} = T T' and
// T^{-1}, the triangular products) against Eigen's LLT and inverse, at both sizes the library uses them.
template <int N>
void expect_factorizations_match_eigen(std::uint32_t seed) {
  using Mat = Eigen::Matrix<double, N, N>;
  using Vec = Eigen::Matrix<double, N, 1>;
  const auto rel = [](const auto& a, const auto& b) { return (a - b).norm() / b.norm(); };
  Random rng(seed);
  for (int n = 0; n < 5; ++n) {
    const Mat M = test::random_spd<N>(rng, 0.1, 10.0);
    const Eigen::LLT<Mat> llt(M);
    ASSERT_EQ(llt.info(), Eigen::Success);
    Ldlt<N> f;
    ASSERT_TRUE(ldlt(M, f));
    const Mat L = Mat(f.L.template triangularView<Eigen::StrictlyLower>()) + Mat::Identity();
    EXPECT_LT(rel(Mat(L * f.inv_d.cwiseInverse().asDiagonal() * L.transpose()), M), 1e-12) << "L D L'";
    Vec b;
    for (int i = 0; i < N; ++i) b[i] = rng.uniform(-1, 1);
    EXPECT_LT(rel(ldlt_solve(f, b), Vec(llt.solve(b))), 1e-12) << "ldlt_solve";
    Mat T;
    ASSERT_EQ(inverse_cholesky_factor(M, T), Status::kOk);
    EXPECT_EQ(Mat(T.template triangularView<Eigen::StrictlyUpper>()), Mat::Zero());
    EXPECT_LT(rel(Mat(T * T.transpose()), Mat(M.inverse())), 1e-12) << "inverse_cholesky_factor";
    Mat T2, T_inv;
    ASSERT_EQ(inverse_cholesky_factor(M, T2, &T_inv), Status::kOk);
    EXPECT_EQ(T2, T);
    EXPECT_EQ(Mat(T_inv.template triangularView<Eigen::StrictlyUpper>()), Mat::Zero());
    EXPECT_LT(rel(T_inv, Mat(T.inverse())), 1e-12) << "inverse_cholesky_factor's T^{-1}";
    // The triangular products read only the lower triangle: NaN above it must not reach them.
    Mat T_nan = T_inv;
    for (int c = 1; c < N; ++c)
      for (int r = 0; r < c; ++r) T_nan(r, c) = std::nan("");
    EXPECT_LT(rel(lower_times(T_nan, b), Vec(T_inv * b)), 1e-14) << "lower_times";
    EXPECT_LT(rel(lower_transpose_times(T_nan, b), Vec(T_inv.transpose() * b)), 1e-14) << "lower_transpose_times";
  }
  // Not positive definite: both factorizations refuse it, as LLT does.
  Mat M = test::random_spd<N>(rng, 0.1, 10.0);
  M -= 0.2 * Mat::Identity();
  ASSERT_NE(Eigen::LLT<Mat>(M).info(), Eigen::Success);
  Ldlt<N> f;
  EXPECT_FALSE(ldlt(M, f));
  Mat T;
  EXPECT_EQ(inverse_cholesky_factor(M, T), Status::kNotPositiveDefinite);
}

TEST(Factorizations, MatchEigenAtTheConfigurationSize) { expect_factorizations_match_eigen<kDof>(51); }
TEST(Factorizations, MatchEigenAtTheActuatedSize) { expect_factorizations_match_eigen<kActuated>(52); }

}  // namespace
}  // namespace bipedpbc
