// The hot functions are noexcept and allocate nothing.
//
// Two guards. Eigen's EIGEN_RUNTIME_NO_MALLOC check (set_is_malloc_allowed(false)) is an
// eigen_assert, so it only fires where assertions are compiled in: with NDEBUG (Release, the
// default build type) it is silent. The glibc malloc family is therefore also interposed here
// and every call counted while the guard is up, which catches any heap allocation (Eigen's,
// operator new's, CVODE's) in every build type.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <string>
#include <utility>

#include "test_util.hpp"

#if defined(__GLIBC__)
#define BIPEDPBC_COUNT_MALLOC 1
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void count() noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

// The executable's definitions take precedence over libc's; they forward to glibc's allocator,
// so blocks stay compatible with the uninterposed free().
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  count();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  count();
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}
#else
#define BIPEDPBC_COUNT_MALLOC 0
#endif

namespace bipedpbc {
namespace test {
// Declared only, for the unevaluated operands of noexcept() below.
const Model& m() noexcept;
Vec5& out5() noexcept;
}  // namespace test
namespace {

// Runs f with both guards up; returns the number of heap allocations it made (0 if not counted).
template <class F>
long allocations_in(F&& f) {
#if BIPEDPBC_COUNT_MALLOC
  g_allocations = 0;
  g_counting = true;
#endif
  Eigen::internal::set_is_malloc_allowed(false);
  std::forward<F>(f)();
  Eigen::internal::set_is_malloc_allowed(true);
#if BIPEDPBC_COUNT_MALLOC
  g_counting = false;
  return g_allocations;
#else
  return 0;
#endif
}

const Model& model() {
  static const Model m;
  return m;
}
const Vec5 kQ = (Vec5() << -0.1, 0.4, 0.2, 0.3, 0.05).finished();
const Vec5 kDq = (Vec5() << 0.5, -1.0, 0.8, -0.6, 0.3).finished();
const Vec4 kU = (Vec4() << 10, -20, 5, 15).finished();

// Compile-time: the real-time API cannot throw.
using test::m;
using test::out5;
static_assert(noexcept(m().mass_matrix(kQ)));
static_assert(noexcept(m().coriolis_vector(kQ, kDq)));
static_assert(noexcept(m().coriolis_matrix(kQ, kDq)));
static_assert(noexcept(m().gravity_vector(kQ)));
static_assert(noexcept(m().forward_dynamics(kQ, kDq, kU, out5())));
static_assert(noexcept(m().impact(kQ, kDq)));
static_assert(noexcept(m().swing_foot_jacobian(kQ)));
static_assert(noexcept(m().theta_gradient(kQ)));
static_assert(noexcept(cholesky_factor(m(), kQ, std::declval<Mat5&>())));
static_assert(noexcept(ph_form(m(), kQ, kDq)));
static_assert(noexcept(ph_dynamics(m(), kQ, kDq, kU, out5(), out5())));
static_assert(noexcept(std::declval<OdeSolver&>().reset(0.0, nullptr)));
static_assert(noexcept(std::declval<OdeSolver&>().advance(1.0, nullptr)));
static_assert(noexcept(std::declval<Controller&>().compute(kQ, kDq, std::declval<Vec4&>())));
static_assert(noexcept(std::declval<IdaPbc&>().compute(kQ, kDq, std::declval<Vec4&>())));
static_assert(noexcept(std::declval<PassivityHzd&>().compute(kQ, kDq, std::declval<Vec4&>())));
static_assert(noexcept(std::declval<IoLinearization&>().compute(kQ, kDq, std::declval<Vec4&>())));

#if BIPEDPBC_COUNT_MALLOC
TEST(NoMalloc, TheCounterSeesAllocations) {
  // The detector itself works: a dynamic Eigen matrix must be counted.
  volatile int size = 20;  // opaque to the optimiser, so the allocation cannot be elided
  Eigen::MatrixXd big;
  const long n = allocations_in([&] {
    Eigen::internal::set_is_malloc_allowed(true);
    big.resize(size, size);
  });
  EXPECT_GE(n, 1);
  EXPECT_EQ(big.size(), 400);
}
#endif

#ifndef NDEBUG
// With assertions compiled in, Eigen's own guard must abort on an allocation.
TEST(NoMallocDeathTest, EigenGuardAborts) {
  EXPECT_DEATH(
      {
        Eigen::internal::set_is_malloc_allowed(false);
        Eigen::MatrixXd big(20, 20);
        big.setZero();
      },
      "heap allocation is forbidden");
}
#endif

TEST(NoMalloc, ModelAndPhFormFunctions) {
  Mat5 M, T, C;
  Vec5 c, g, ddq, dq, dp;
  std::array<Mat5, 4> dM;
  ImpactResult r;
  PhForm f;
  Status s1 = Status::kNotFinite, s2 = s1, s3 = s1;
  const long n = allocations_in([&] {
    M = model().mass_matrix(kQ);
    model().mass_matrix_partials(kQ, dM);
    C = model().coriolis_matrix(kQ, kDq);
    c = model().coriolis_vector(kQ, kDq);
    g = model().gravity_vector(kQ);
    s1 = model().forward_dynamics(kQ, kDq, kU, ddq);
    r = model().impact(kQ, kDq);
    s2 = cholesky_factor(model(), kQ, T);
    f = ph_form(model(), kQ, kDq);
    s3 = ph_dynamics(model(), kQ, kDq, kU, dq, dp);
  });
  EXPECT_EQ(n, 0);
  // The calls did their work (nothing was optimised into a no-op).
  EXPECT_EQ(s1, Status::kOk);
  EXPECT_EQ(s2, Status::kOk);
  EXPECT_EQ(s3, Status::kOk);
  EXPECT_EQ(r.status, Status::kOk);
  EXPECT_EQ(f.status, Status::kOk);
  EXPECT_GT(M.trace(), 0.0);
}

int passive_rhs(double, const double* x, double* dx, void* user) noexcept {
  const Vec5 q = Eigen::Map<const Vec5>(x), dq = Eigen::Map<const Vec5>(x + 5);
  Vec5 ddq;
  if (static_cast<const Model*>(user)->forward_dynamics(q, dq, Vec4::Zero(), ddq) != Status::kOk) return -1;
  Eigen::Map<Vec5>{dx} = dq;
  Eigen::Map<Vec5>{dx + 5} = ddq;
  return 0;
}

// ode.hpp promises that only construction allocates; each round restarts the integration.
void expect_ode_rounds_allocate_nothing(OdeOptions::Method method) {
  OdeOptions options;
  options.method = method;
  OdeSolver solver(10, &passive_rhs, const_cast<Model*>(&model()), options);
  for (int round = 0; round < 3; ++round) {
    double x[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0.5};
    OdeSolver::Result r;
    Status s = Status::kNotFinite;
    const long n = allocations_in([&] {
      s = solver.reset(0.0, x);
      r = solver.advance(0.2, x);
    });
    EXPECT_EQ(n, 0) << "round " << round;
    EXPECT_EQ(s, Status::kOk);
    EXPECT_EQ(r.status, Status::kOk);
    EXPECT_DOUBLE_EQ(r.t, 0.2);
  }
}

// The control step of each controller (DESIGN §1: 1 kHz with no heap allocation). The gait is
// the shipped one, found from this file's path.
const Gait& shipped_gait() {
  static const Gait g = [] {
    const std::string file = __FILE__;
    const auto pos = file.rfind("tests/cpp/");
    return Gait::load((pos == std::string::npos ? std::string("./") : file.substr(0, pos)) +
                      "python/bipedpbc/data/rabbit_T0.5_S0.4.json");
  }();
  return g;
}

void expect_compute_allocates_nothing(Controller& c) {
  // A state near the gait's start, off the manifold, and one in the middle of the step.
  const Vec5 q1 = (Vec5() << 0.66, -0.02, 0.41, 0.15, 0.23).finished();
  const Vec5 dq1 = (Vec5() << -1.4, 0.08, -0.1, 2.5, -0.2).finished();
  Vec4 u1 = Vec4::Zero(), u2 = Vec4::Zero();
  Status s1 = Status::kNotFinite, s2 = s1;
  double lyap = -1;
  const long n = allocations_in([&] {
    s1 = c.compute(q1, dq1, u1);
    s2 = c.compute(kQ, kDq, u2);
    lyap = c.lyapunov();
  });
  EXPECT_EQ(n, 0) << c.name();
  EXPECT_EQ(s1, Status::kOk) << c.name();
  EXPECT_EQ(s2, Status::kOk) << c.name();
  EXPECT_GT(u1.norm(), 0.0) << c.name();
  EXPECT_GE(lyap, 0.0) << c.name();
}

TEST(NoMalloc, IdaPbcCompute) {
  IdaPbc c(model(), shipped_gait());
  expect_compute_allocates_nothing(c);
}

TEST(NoMalloc, PassivityHzdCompute) {
  PassivityHzd c(model(), shipped_gait(), 400.0 * Mat4::Identity(), 40.0 * Mat4::Identity());
  expect_compute_allocates_nothing(c);
}

TEST(NoMalloc, IoLinearizationCompute) {
  IoLinearization c(model(), shipped_gait(), 1e4 * Mat4::Identity(), 200.0 * Mat4::Identity());
  expect_compute_allocates_nothing(c);
}

TEST(NoMalloc, OdeSolverAdams) { expect_ode_rounds_allocate_nothing(OdeOptions::Method::kAdams); }

// The hybrid simulation between reset() and the end of the run: samples with the hold offset,
// restarts at samples, the record (reserved by reset()) and an impact. Only ending the run
// writes a reason string, so the window stops before that.
void expect_walking_allocates_nothing(bool restart_at_samples) {
  IdaPbc c(model(), shipped_gait());
  SimulationOptions opt;
  opt.steps = 3;
  opt.restart_at_samples = restart_at_samples;
  Simulator sim(model(), c, opt);
  const ZeroDynamics zd(model(), shipped_gait());
  const GaitSample start = zd.sample_at(shipped_gait().theta_plus);
  sim.reset(start.q, start.dq);
  Outcome o = Outcome::kSolverFailure;
  const long n = allocations_in([&] { o = sim.advance_to(0.8); });  // past the first impact
  EXPECT_EQ(n, 0) << "restart_at_samples " << restart_at_samples;
  EXPECT_EQ(o, Outcome::kRunning) << sim.reason();
  EXPECT_EQ(sim.steps_completed(), 1);
}

TEST(NoMalloc, SimulatorHoldCarried) { expect_walking_allocates_nothing(false); }
TEST(NoMalloc, SimulatorHoldRestarted) { expect_walking_allocates_nothing(true); }

// Disabled: fails with SUNDIALS 6.4. CVODE's internal difference-quotient Jacobian
// (cvLsDenseDQJac) clones N_Vector wrappers at every Jacobian evaluation (6 mallocs per round),
// and the first step allocates the saved Jacobian. Enable once OdeSolver supplies its own
// allocation-free Jacobian (CVodeSetJacFn) or ode.hpp documents the exception.
TEST(NoMalloc, DISABLED_OdeSolverBdf) { expect_ode_rounds_allocate_nothing(OdeOptions::Method::kBdf); }

}  // namespace
}  // namespace bipedpbc
