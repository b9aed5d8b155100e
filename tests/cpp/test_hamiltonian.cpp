// Port-Hamiltonian form: the factor T, its derivatives, S, and equality of the (q, p) flow with
// the Lagrangian flow under a nonzero torque.
#include <gtest/gtest.h>

#include "test_util.hpp"

namespace bipedpbc {
namespace {

using test::derivative;
using test::error;
using test::kFdTol;
using test::Random;

constexpr int kSamples = 20;

TEST(Hamiltonian, TIsLowerTriangularWithTTransposeEqualToInverseMass) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-1.5, 1.5);
    Mat5 T;
    ASSERT_EQ(cholesky_factor(model, q, T), Status::kOk);
    EXPECT_EQ(Mat5(T.triangularView<Eigen::StrictlyUpper>()), Mat5::Zero());
    EXPECT_GT(T.diagonal().minCoeff(), 0.0);
    EXPECT_LT(error(Mat5(T * T.transpose() * model.mass_matrix(q)), Mat5::Identity()), 1e-12);
  }
}

TEST(Hamiltonian, PhFormDerivativesSkewnessAndPartition) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-1.5, 1.5), p = rng.vec5(-3, 3);
    const PhForm f = ph_form(model, q, p);
    ASSERT_EQ(f.status, Status::kOk);
    for (int i = 0; i < 4; ++i) {
      const Mat5 fd = derivative([&](double t) {
        Mat5 T;
        cholesky_factor(model, q + t * Vec5::Unit(i), T);
        return T;
      });
      EXPECT_LT(error(f.dT[i], fd), kFdTol) << "dT/dq" << i + 1;
    }
    EXPECT_LT((f.S + f.S.transpose()).norm(), 1e-12 * f.S.norm());
    EXPECT_LT(error(f.grad_V, model.gravity_vector(q)), 1e-14);

    const PhPartition b = partition(f);
    EXPECT_EQ(b.T_aa, Mat4(f.T.topLeftCorner<4, 4>()));
    EXPECT_EQ(b.T_au, Vec4(f.T.block<1, 4>(4, 0).transpose()));
    EXPECT_EQ(b.t_uu, f.T(4, 4));
    EXPECT_EQ(b.S_aa, Mat4(f.S.topLeftCorner<4, 4>()));
    EXPECT_EQ(b.S_au, Vec4(f.S.block<4, 1>(0, 4)));
  }
}

TEST(Hamiltonian, MomentaAndEnergy) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-1.5, 1.5), dq = rng.vec5(-3, 3);
    Mat5 T;
    ASSERT_EQ(cholesky_factor(model, q, T), Status::kOk);
    const Vec5 p = momenta(model, q, dq);
    EXPECT_LT(error(p, Vec5(T.transpose() * model.mass_matrix(q) * dq)), 1e-12);
    EXPECT_NEAR(0.5 * p.squaredNorm() + model.potential_energy(q), model.energy(q, dq),
                1e-12 * std::abs(model.energy(q, dq)));
  }
}

TEST(Hamiltonian, PhFlowEqualsLagrangianFlow) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const Vec5 q = rng.vec5(-1.5, 1.5), dq = rng.vec5(-3, 3);
    const Vec4 u = rng.vec4(-50, 50);
    Vec5 ddq;
    ASSERT_EQ(model.forward_dynamics(q, dq, u, ddq), Status::kOk);
    const Vec5 p = momenta(model, q, dq);
    Vec5 dq_ph, dp_ph;
    ASSERT_EQ(ph_dynamics(model, q, p, u, dq_ph, dp_ph), Status::kOk);
    EXPECT_LT(error(dq_ph, dq), 1e-12);
    // d/dt p(q(t), dq(t)) along the Lagrangian trajectory through (q, dq) with acceleration ddq.
    const Vec5 dp = derivative([&](double t) { return momenta(model, q + t * dq, dq + t * ddq); });
    EXPECT_LT(error(dp_ph, dp), kFdTol) << "u = " << u.transpose();
  }
}

}  // namespace
}  // namespace bipedpbc
