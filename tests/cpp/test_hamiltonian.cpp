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

// p = T^{-1} dq; a failure fails the test.
VecQ momenta_at(const Model& model, const VecQ& q, const VecQ& dq) {
  VecQ p;
  EXPECT_EQ(momenta(model, q, dq, p), Status::kOk);
  return p;
}

TEST(Hamiltonian, TIsLowerTriangularWithTTransposeEqualToInverseMass) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5);
    MatQ T;
    ASSERT_EQ(cholesky_factor(model, q, T), Status::kOk);
    EXPECT_EQ(MatQ(T.triangularView<Eigen::StrictlyUpper>()), MatQ::Zero());
    EXPECT_GT(T.diagonal().minCoeff(), 0.0);
    EXPECT_LT(error(MatQ(T * T.transpose() * model.mass_matrix(q)), MatQ::Identity()), 1e-12);
  }
}

TEST(Hamiltonian, PhFormDerivativesSkewnessAndPartition) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5), p = rng.vec_q(-3, 3);
    PhForm f;
    ASSERT_EQ(ph_form(model, q, p, f), Status::kOk);
    for (int i = 0; i < kActuated; ++i) {
      const MatQ fd = derivative([&](double t) {
        MatQ T;
        cholesky_factor(model, q + t * VecQ::Unit(i), T);
        return T;
      });
      EXPECT_LT(error(f.dT[i], fd), kFdTol) << "dT/dq" << i + 1;
    }
    EXPECT_LT((f.S + f.S.transpose()).norm(), 1e-12 * f.S.norm());
    EXPECT_LT(error(f.grad_V, model.gravity_vector(q)), 1e-14);

    const PhPartition b = partition(f);
    constexpr int a = kActuated, u = kUnactuated;
    EXPECT_EQ(b.T_aa, MatU(f.T.topLeftCorner<a, a>()));
    EXPECT_EQ(b.T_au, VecU(f.T.block<1, a>(u, 0).transpose()));
    EXPECT_EQ(b.t_uu, f.T(u, u));
    EXPECT_EQ(b.S_aa, MatU(f.S.topLeftCorner<a, a>()));
    EXPECT_EQ(b.S_au, VecU(f.S.block<a, 1>(0, u)));
  }
}

TEST(Hamiltonian, TheLawsFormIsThePhFormWithDTAlongTheVelocity) {
  // ph_rate_at (what IDA-PBC uses): T, grad V as ph_form_at's, and S and dT/dt = sum_i dT/dq_i dq_i
  // as the definitions give them from ph_form_at's dT_i (which the finite-difference test checks):
  // S = J T - (J T)' with column i of J = dT_i' p0, p0 = T^{-T} p = M dq. The law applies S and
  // dT/dt to vectors without forming them: S_aa_times, S_au and dT_dt_times agree with those
  // matrices to rounding (dT_dt() is dT_dt_times column by column).
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5), dq = rng.vec_q(-3, 3), z = rng.vec_q(-2, 2);
    const ModelTerms m = model.terms(q, dq, ModelTerms::kMass | ModelTerms::kSineWeights | ModelTerms::kGravity);
    PhForm f;
    PhRate r;
    VecQ p_form, p_rate;
    ASSERT_EQ(ph_form_at(m, dq, f, p_form), Status::kOk);
    ASSERT_EQ(ph_rate_at(m, dq, r, p_rate), Status::kOk);
    EXPECT_EQ(r.T, f.T);
    EXPECT_EQ(r.grad_V, f.grad_V);
    EXPECT_EQ(p_rate, p_form);
    const VecQ p0 = m.M * dq;
    MatQ J = MatQ::Zero();
    for (int i = 0; i < kActuated; ++i) J.col(i) = f.dT[i].transpose() * p0;
    const MatQ S = J * f.T - (J * f.T).transpose();
    EXPECT_LT(error(r.S(), S), 1e-13);
    const VecU x = z.head<kActuated>();
    EXPECT_LT(error(r.S_aa_times(x), VecU(S.topLeftCorner<kActuated, kActuated>() * x)), 1e-13);
    EXPECT_LT(error(r.S_au(), VecU(S.topRightCorner<kActuated, 1>())), 1e-13);
    MatQ dT_dt = MatQ::Zero();
    for (int i = 0; i < kActuated; ++i) dT_dt += f.dT[i] * dq[i];
    EXPECT_LT(error(r.dT_dt(), dT_dt), 1e-14);
    EXPECT_LT(error(r.dT_dt_times<kActuated>(x), VecU(dT_dt.topLeftCorner<kActuated, kActuated>() * x)), 1e-14);
  }
}

TEST(Hamiltonian, MomentaAndEnergy) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5), dq = rng.vec_q(-3, 3);
    MatQ T;
    ASSERT_EQ(cholesky_factor(model, q, T), Status::kOk);
    const VecQ p = momenta_at(model, q, dq);
    EXPECT_LT(error(p, VecQ(T.transpose() * model.mass_matrix(q) * dq)), 1e-12);
    EXPECT_NEAR(0.5 * p.squaredNorm() + model.potential_energy(q), model.energy(q, dq),
                1e-12 * std::abs(model.energy(q, dq)));
  }
}

TEST(Hamiltonian, PhFlowEqualsLagrangianFlow) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-1.5, 1.5), dq = rng.vec_q(-3, 3);
    const VecU u = rng.vec_u(-50, 50);
    VecQ ddq;
    ASSERT_EQ(model.forward_dynamics(q, dq, u, ddq), Status::kOk);
    const VecQ p = momenta_at(model, q, dq);
    VecQ dq_ph, dp_ph;
    ASSERT_EQ(ph_dynamics(model, q, p, u, dq_ph, dp_ph), Status::kOk);
    EXPECT_LT(error(dq_ph, dq), 1e-12);
    // d/dt p(q(t), dq(t)) along the Lagrangian trajectory through (q, dq) with acceleration ddq.
    const VecQ dp = derivative([&](double t) { return momenta_at(model, q + t * dq, dq + t * ddq); });
    EXPECT_LT(error(dp_ph, dp), kFdTol) << "u = " << u.transpose();
  }
}

}  // namespace
}  // namespace bipedpbc
