// Rigid impact of the swing foot and relabelling: contact and lift-off velocities, momentum and
// energy balances, the sign of the normal impulse, and the geometry of the relabelling.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "test_util.hpp"

namespace bipedpbc {
namespace {

using test::error;
using test::Random;

constexpr int kSamples = 20;

// A pre-impact configuration: stance leg behind (theta ~ 0.25), swing foot ahead on the ground,
// found by Newton on the swing hip angle q2 from the straight-leg mirror image q2 = 2 q5 - q1.
VecQ contact_configuration(const Model& model, Random& rng) {
  VecQ q;
  q[4] = rng.uniform(0.0, 0.2);                   // torso
  q[0] = q[4] - 0.25 + rng.uniform(-0.05, 0.05);  // stance hip
  q[2] = rng.uniform(0.0, 0.3);                   // stance knee
  q[3] = rng.uniform(0.0, 0.3);                   // swing knee
  q[1] = 2 * q[4] - q[0];
  for (int it = 0; it < 50 && std::abs(model.swing_foot(q).y()) > 1e-14; ++it)
    q[1] -= model.swing_foot(q).y() / model.swing_foot_jacobian(q)(1, 1);
  return q;
}

TEST(Impact, StrikingFootSticksAndOldStanceFootLeavesWithLiftoffVelocity) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = contact_configuration(model, rng), dq = rng.vec_q(-2, 2);
    ASSERT_NEAR(model.swing_foot(q).y(), 0.0, 1e-12);
    ASSERT_GT(model.swing_foot(q).x(), 0.1);
    ImpactResult r;
    ASSERT_EQ(model.impact(q, dq, r), Status::kOk);
    EXPECT_EQ(r.q_plus, Model::relabel(q));
    // Pre-impact labelling, extended coordinates: base (old stance foot) velocity liftoff,
    // joint velocities relabel(dq_plus); the striking foot must be at rest.
    const Vec2 strike = model.swing_foot_velocity(q, Model::relabel(r.dq_plus)) + r.liftoff_velocity;
    EXPECT_LT(strike.norm(), 1e-10 * std::max(1.0, r.liftoff_velocity.norm()));
    // New labelling: the new stance foot is pinned, the old one is the swing foot.
    EXPECT_LT(error(model.swing_foot_velocity(r.q_plus, r.dq_plus), r.liftoff_velocity), 1e-10);
  }
}

TEST(Impact, MomentumAndEnergyBalances) {
  const Model model;
  const double mtot = model.parameters().total_mass();
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = contact_configuration(model, rng), dq = rng.vec_q(-2, 2);
    ImpactResult r;
    ASSERT_EQ(model.impact(q, dq, r), Status::kOk);
    // Linear momentum: m (v_com+ - v_com-) = ground impulse (the only external impulse).
    const Mat2Q Jc = model.center_of_mass_jacobian(q);
    const Vec2 vcom_minus = Jc * dq;
    const Vec2 vcom_plus = r.liftoff_velocity + Jc * Model::relabel(r.dq_plus);
    EXPECT_LT(error(Vec2(mtot * (vcom_plus - vcom_minus)), r.impulse), 1e-10);
    // A plastic impact loses exactly -1/2 F . v_foot- (and so never gains energy).
    const double ke_minus = model.kinetic_energy(q, dq);
    const double ke_plus = model.kinetic_energy(r.q_plus, r.dq_plus);
    EXPECT_LE(ke_plus, ke_minus);
    EXPECT_NEAR(ke_minus - ke_plus, -0.5 * r.impulse.dot(model.swing_foot_velocity(q, dq)),
                1e-10 * ke_minus);
  }
}

TEST(Impact, NormalImpulseOpposesTheNormalFootVelocity) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = contact_configuration(model, rng);
    const Mat2Q J = model.swing_foot_jacobian(q);
    const VecQ dq0 = rng.vec_q(-2, 2);
    // Random joint velocities corrected (least squares) to a purely normal foot velocity: the
    // impulse is -Lambda v with Lambda SPD, so its normal part has the sign of -v_z.
    for (const double vz : {-0.5, 0.5}) {
      const VecQ dq = dq0 + J.transpose() * (J * J.transpose()).ldlt().solve(Vec2(0, vz) - J * dq0);
      ASSERT_LT(error(model.swing_foot_velocity(q, dq), Vec2(0, vz)), 1e-12);
      ImpactResult r;
      ASSERT_EQ(model.impact(q, dq, r), Status::kOk);
      if (vz < 0) EXPECT_GT(r.impulse.y(), 0.0) << "downward strike must push the foot up";
      else EXPECT_LT(r.impulse.y(), 0.0);
    }
  }
}

TEST(Impact, RelabelIsAnInvolutionThatSwapsTheLegs) {
  const Model model;
  Random rng;
  for (int n = 0; n < kSamples; ++n) {
    const VecQ q = rng.vec_q(-2, 2);
    const VecQ r = Model::relabel(q);
    EXPECT_EQ(Model::relabel(r), q);
    EXPECT_EQ(r, (VecQ() << q[1], q[0], q[3], q[2], q[4]).finished());
    // Same robot seen from the other foot: the feet swap and the hip shifts by the step.
    EXPECT_LT(error(model.swing_foot(r), Vec2(-model.swing_foot(q))), 1e-12);
    EXPECT_LT(error(model.hip(r), Vec2(model.hip(q) - model.swing_foot(q))), 1e-12);
  }
}

}  // namespace
}  // namespace bipedpbc
