// The CVODE wrapper on the passive robot (u = 0, stance foot pinned, no ground): energy is
// conserved with both methods, root finding stops at a falling hip-height crossing, the
// caller's error weights are the ones CVODE uses, and the wrapper's vector kernels compute what
// SUNDIALS' own do.
#include <gtest/gtest.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "test_util.hpp"

namespace bipedpbc {
namespace {

// User data of the callbacks: the model and the hip height of the root function.
struct Passive {
  Model model;
  double hip_height = 0.6;
};

// x = (q, dq); never throws (the OdeRhs type requires noexcept).
int passive_rhs(double, const double* x, double* dx, void* user) noexcept {
  const Model& model = static_cast<const Passive*>(user)->model;
  const VecQ q = Eigen::Map<const VecQ>(x), dq = Eigen::Map<const VecQ>(x + kDof);
  VecQ ddq;
  if (model.forward_dynamics(q, dq, VecU::Zero(), ddq) != Status::kOk) return -1;
  Eigen::Map<VecQ>{dx} = dq;
  Eigen::Map<VecQ>{dx + kDof} = ddq;
  return 0;
}

// g0: hip height minus the threshold (masked to falling crossings);
// g1 = t - 0.01 rises only, so a -1 direction must mask it.
int hip_roots(double t, const double* x, double* g, void* user) noexcept {
  const Passive& p = *static_cast<const Passive*>(user);
  g[0] = p.model.hip(Eigen::Map<const VecQ>(x)).y() - p.hip_height;
  g[1] = t - 0.01;
  return 0;
}

VecX initial_state() {
  test::Random rng;
  VecX x;
  x.head<kDof>() = rng.vec_q(-0.3, 0.3);
  x.tail<kDof>() = rng.vec_q(-2, 2);
  return x;
}

// Largest |E(t) - E(0)| / |E(0)| over 3 s, sampled every 0.05 s.
double max_energy_drift(OdeOptions::Method method, double rtol) {
  Passive user;
  OdeOptions options;
  options.method = method;
  options.rtol = options.atol = rtol;
  OdeSolver solver(kStateSize, &passive_rhs, &user, options);
  VecX x = initial_state();
  const double e0 = user.model.energy(x.head<kDof>(), x.tail<kDof>());
  EXPECT_GT(std::abs(e0), 100.0);  // ~ m g h of the upright robot: a meaningful scale
  EXPECT_EQ(solver.reset(0.0, x.data()), Status::kOk);
  double drift = 0;
  for (int k = 1; k <= 60; ++k) {
    OdeSolver::Result r;
    EXPECT_EQ(solver.advance(0.05 * k, x.data(), r), Status::kOk) << solver.last_message();
    EXPECT_DOUBLE_EQ(r.t, 0.05 * k);
    drift = std::max(drift, std::abs(user.model.energy(x.head<kDof>(), x.tail<kDof>()) - e0) / std::abs(e0));
  }
  return drift;
}

// CVODE bounds the local error per step by ~rtol; over the 2500 (Adams) to 5000 (BDF) steps of
// this fast passive motion (|dq| reaches 60 rad/s) the global error can grow to ~steps x rtol,
// hence a bound of 1e4 rtol. Measured with SUNDIALS 6.4: 260 rtol (Adams), 400 rtol (BDF).
constexpr double kRtol = 1e-10;

TEST(OdeSolver, PassiveEnergyIsConservedWithAdams) {
  EXPECT_LT(max_energy_drift(OdeOptions::Method::kAdams, kRtol), 1e4 * kRtol);
}

TEST(OdeSolver, PassiveEnergyIsConservedWithBdf) {
  EXPECT_LT(max_energy_drift(OdeOptions::Method::kBdf, kRtol), 1e4 * kRtol);
}

TEST(OdeSolver, StopsAtAFallingHipHeightRoot) {
  Passive user;
  OdeSolver solver(kStateSize, &passive_rhs, &user, OdeOptions{}, 2, &hip_roots);
  const int directions[2] = {-1, -1};
  ASSERT_EQ(solver.set_root_direction(directions), Status::kOk);
  // Nearly upright (hip at 0.8 m) and tipping forward.
  VecX x0 = VecX::Zero();
  x0[kUnactuated] = 0.5;
  VecX x = x0;
  ASSERT_EQ(solver.reset(0.0, x.data()), Status::kOk);
  OdeSolver::Result r;
  ASSERT_EQ(solver.advance(3.0, x.data(), r), Status::kOk) << solver.last_message();
  ASSERT_TRUE(r.root);
  EXPECT_EQ(r.flag, 2);
  EXPECT_EQ(r.roots_found[0], -1);  // g0 falling
  EXPECT_EQ(r.roots_found[1], 0);   // g1 rose at t = 0.01 but is masked
  EXPECT_GT(r.t, 0.01);
  EXPECT_LT(r.t, 3.0);
  const VecQ q = x.head<kDof>(), dq = x.tail<kDof>();
  EXPECT_NEAR(user.model.hip(q).y(), user.hip_height, 1e-9);
  EXPECT_LT(user.model.hip(q + 1e-3 * dq).y(), user.model.hip(q).y());  // really falling

  // The returned state belongs to the returned time: integrate to r.t without roots.
  OdeSolver plain(kStateSize, &passive_rhs, &user);
  VecX y = x0;
  ASSERT_EQ(plain.reset(0.0, y.data()), Status::kOk);
  OdeSolver::Result ry;
  ASSERT_EQ(plain.advance(r.t, y.data(), ry), Status::kOk);
  EXPECT_LT((y - x).norm(), 1e-7 * y.norm());
}

// 1 / (rtol |x| + atol) as CVODE forms it from scalar tolerances, times a factor.
constexpr double kWeightRtol = 1e-9;
double weight_factor = 1.0;
int tolerance_weights(double, const double* x, double* w, void*) noexcept {
  for (int i = 0; i < kStateSize; ++i) w[i] = weight_factor / (kWeightRtol * std::abs(x[i]) + kWeightRtol);
  return 0;
}

// One second of the passive motion; returns the CVODE steps taken.
long run_passive(OdeSolver& solver, VecX& x) {
  x = initial_state();
  EXPECT_EQ(solver.reset(0.0, x.data()), Status::kOk);
  OdeSolver::Result r;
  EXPECT_EQ(solver.advance(1.0, x.data(), r), Status::kOk) << solver.last_message();
  return solver.steps();
}

TEST(OdeSolver, UsesTheCallersErrorWeights) {
  Passive user;
  OdeOptions options;
  options.rtol = options.atol = kWeightRtol;
  OdeSolver by_tolerances(kStateSize, &passive_rhs, &user, options), by_weights(kStateSize, &passive_rhs, &user, options);
  ASSERT_EQ(by_weights.set_error_weights(&tolerance_weights), Status::kOk);
  VecX a, b;
  weight_factor = 1.0;
  const long steps_a = run_passive(by_tolerances, a), steps_b = run_passive(by_weights, b);
  // The same weights: the same steps and, up to how rtol |x| + atol is rounded (bit for bit on
  // x86-64; a compiler that fuses the multiply-add rounds it once), the same result.
  EXPECT_EQ(steps_a, steps_b);
  EXPECT_LT((a - b).norm(), 1e-13 * a.norm());
  // Weights 100 times smaller accept 100 times larger errors: fewer steps, a different result.
  weight_factor = 0.01;
  OdeSolver loose(kStateSize, &passive_rhs, &user, options);
  ASSERT_EQ(loose.set_error_weights(&tolerance_weights), Status::kOk);
  VecX c;
  EXPECT_LT(run_passive(loose, c), steps_a * 3 / 4);
  EXPECT_GT((c - a).norm(), 1e-8 * a.norm());
  weight_factor = 1.0;
  EXPECT_EQ(by_weights.set_error_weights(nullptr), Status::kSolverFailure);
}

int sundials_rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
  return passive_rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), user);
}

TEST(OdeSolver, VectorKernelsComputeWhatSundialsOwnDo) {
  // The same Adams set-up straight on CVODE with SUNDIALS' serial vector.
  Passive user;
  SUNContext ctx = nullptr;
  ASSERT_EQ(SUNContext_Create(nullptr, &ctx), 0);
  VecX x0 = initial_state();
  N_Vector y = N_VNew_Serial(kStateSize, ctx);
  std::memcpy(N_VGetArrayPointer(y), x0.data(), sizeof(double) * kStateSize);
  void* mem = CVodeCreate(CV_ADAMS, ctx);
  SUNNonlinearSolver nls = SUNNonlinSol_FixedPoint(y, 0, ctx);
  ASSERT_EQ(CVodeInit(mem, &sundials_rhs, 0.0, y), CV_SUCCESS);
  ASSERT_EQ(CVodeSetUserData(mem, &user), CV_SUCCESS);
  ASSERT_EQ(CVodeSStolerances(mem, kWeightRtol, kWeightRtol), CV_SUCCESS);
  ASSERT_EQ(CVodeSetNonlinearSolver(mem, nls), CV_SUCCESS);
  ASSERT_EQ(CVodeSetMaxNumSteps(mem, 100000), CV_SUCCESS);
  ASSERT_EQ(CVodeSetStopTime(mem, 1.0), CV_SUCCESS);  // as OdeSolver::advance
  realtype t = 0;
  ASSERT_EQ(CVode(mem, 1.0, y, &t, CV_NORMAL), CV_SUCCESS);
  long sundials_steps = 0;
  CVodeGetNumSteps(mem, &sundials_steps);
  const VecX reference = Eigen::Map<const VecX>(N_VGetArrayPointer(y));
  CVodeFree(&mem);
  SUNNonlinSolFree(nls);
  N_VDestroy(y);
  SUNContext_Free(&ctx);

  OdeOptions options;
  options.rtol = options.atol = kWeightRtol;
  OdeSolver solver(kStateSize, &passive_rhs, &user, options);
  VecX x;
  EXPECT_EQ(run_passive(solver, x), sundials_steps);
  // Same steps and the same result up to round-off: the fused kernels sum in another order, and
  // over this fast motion that shows as 3e-13 relative. A kernel computing anything else would
  // change the step sequence or leave errors of the order of the tolerance (1e-9) or larger.
  EXPECT_LT((x - reference).norm(), 1e-11 * reference.norm());
}

TEST(OdeSolver, RejectsInvalidSetUp) {
  Passive user;
  EXPECT_THROW(OdeSolver(0, &passive_rhs, &user), Error);
  EXPECT_THROW(OdeSolver(kStateSize, nullptr, &user), Error);
  EXPECT_THROW(OdeSolver(kStateSize, &passive_rhs, &user, OdeOptions{}, 1, nullptr), Error);
  OdeOptions bad;
  bad.rtol = 0;
  EXPECT_THROW(OdeSolver(kStateSize, &passive_rhs, &user, bad), Error);
}

}  // namespace
}  // namespace bipedpbc
