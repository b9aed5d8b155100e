#include "bipedpbc/ode.hpp"
#include "bipedpbc/types.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>

namespace bipedpbc {

namespace {
// Debian's libsundials is compiled without optimization (its N_VLinearSum_Serial spills every
// argument to the stack and costs ~300 instructions for 10 elements), and CVODE spends most of
// a step in these vector kernels. The serial vector's operations table is public API, so the
// ones CVODE uses per step are replaced by these optimized loops (same definitions). An output
// may be one of the inputs (z = x or y; z = any X[j]; Z[j] = Y[j], as CVODE calls them, but not
// Z[j] = x): each output element is formed from inputs read before it is written. Kernels<kStateSize>
// know the simulator's length at compile time, so their loops unroll into SSE2 pairs through a
// register buffer (each element computed as in the loop: the same bits); Kernels<0> serve any length.
template <int N>
struct SerialKernels {
  static sunindextype n(N_Vector v) { return N > 0 ? N : NV_LENGTH_S(v); }
  static double* d(N_Vector v) { return NV_DATA_S(v); }
  static void linear_sum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
    const double *xd = d(x), *yd = d(y);
    double* zd = d(z);
    if constexpr (N == 0) {
      for (sunindextype i = 0, m = n(x); i < m; ++i) zd[i] = a * xd[i] + b * yd[i];
    } else {  // through registers: z may be x or y, which would otherwise keep the loop scalar
      double r[N];
      for (int i = 0; i < N; ++i) r[i] = a * xd[i] + b * yd[i];
      std::copy(r, r + N, zd);
    }
  }
  static void constant(realtype c, N_Vector z) {
    double* zd = d(z);
    for (sunindextype i = 0, m = n(z); i < m; ++i) zd[i] = c;
  }
  static void scale(realtype c, N_Vector x, N_Vector z) {
    const double* xd = d(x);
    double* zd = d(z);
    if constexpr (N == 0) {
      for (sunindextype i = 0, m = n(x); i < m; ++i) zd[i] = c * xd[i];
    } else {
      double r[N];
      for (int i = 0; i < N; ++i) r[i] = c * xd[i];
      std::copy(r, r + N, zd);
    }
  }
  static realtype wsqrsum(N_Vector x, N_Vector w) {
    const double *xd = d(x), *wd = d(w);
    double sum = 0.0;
    for (sunindextype i = 0, m = n(x); i < m; ++i) sum += (xd[i] * wd[i]) * (xd[i] * wd[i]);
    return sum;
  }
  static realtype wrms_norm(N_Vector x, N_Vector w) {
    return std::sqrt(wsqrsum(x, w) / static_cast<double>(n(x)));
  }
  static int linear_combination(int nv, realtype* c, N_Vector* X, N_Vector z) {
    if constexpr (N == 0) {
      double* zd = d(z);
      for (sunindextype i = 0, m = n(z); i < m; ++i) {
        double sum = 0.0;
        for (int j = 0; j < nv; ++j) sum += c[j] * d(X[j])[i];
        zd[i] = sum;
      }
      return 0;
    } else {
      // The same sums in the same order, vector by vector into registers (z may be one of X).
      double sum[N] = {};
      for (int j = 0; j < nv; ++j) {
        const double cj = c[j], *xd = d(X[j]);
        for (int i = 0; i < N; ++i) sum[i] += cj * xd[i];
      }
      std::copy(sum, sum + N, d(z));
      return 0;
    }
  }
  static int scale_add_multi(int nv, realtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
    const double* xd = d(x);
    for (int j = 0; j < nv; ++j) {
      const double* yd = d(Y[j]);
      double* zd = d(Z[j]);
      if constexpr (N == 0) {
        for (sunindextype i = 0, m = n(x); i < m; ++i) zd[i] = a[j] * xd[i] + yd[i];
      } else {
        double r[N];
        for (int i = 0; i < N; ++i) r[i] = a[j] * xd[i] + yd[i];
        std::copy(r, r + N, zd);
      }
    }
    return 0;
  }
  static int scale_vector_array(int nv, realtype* c, N_Vector* X, N_Vector* Z) {
    for (int j = 0; j < nv; ++j) scale(c[j], X[j], Z[j]);
    return 0;
  }
  static void install(N_Vector v) {
    N_VEnableFusedOps_Serial(v, SUNTRUE);
    v->ops->nvlinearsum = linear_sum;
    v->ops->nvconst = constant;
    v->ops->nvscale = scale;
    v->ops->nvwsqrsumlocal = wsqrsum;
    v->ops->nvwrmsnorm = wrms_norm;
    v->ops->nvlinearcombination = linear_combination;
    v->ops->nvscaleaddmulti = scale_add_multi;
    v->ops->nvscalevectorarray = scale_vector_array;
  }
};
}  // namespace

struct OdeCallbacks {
  static int rhs(realtype t, N_Vector y, N_Vector ydot, void* data) {
    auto* self = static_cast<OdeSolver*>(data);
    return self->rhs_(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), self->user_);
  }
  static int roots(realtype t, N_Vector y, realtype* g, void* data) {
    auto* self = static_cast<OdeSolver*>(data);
    return self->roots_(t, N_VGetArrayPointer(y), g, self->user_);
  }
  static int weights(N_Vector y, N_Vector w, void* data) {
    auto* self = static_cast<OdeSolver*>(data);
    realtype t = 0.0;  // CVODE forms the weights at its current time, tn
    if (CVodeGetCurrentTime(self->mem_, &t) != CV_SUCCESS) return -1;
    return self->weights_(t, N_VGetArrayPointer(y), N_VGetArrayPointer(w), self->user_);
  }
  // Keep CVODE's messages instead of printing them: the caller reports through Status.
  static void error(int, const char* module, const char* function, char* msg, void* data) {
    auto* self = static_cast<OdeSolver*>(data);
    std::snprintf(self->message_, sizeof self->message_, "%s %s: %s", module, function, msg);
  }
};

OdeSolver::OdeSolver(int n, OdeRhs rhs, void* user, const OdeOptions& options, int n_roots,
                     OdeRoots roots)
    : n_(n), n_roots_(n_roots), rhs_(rhs), roots_(roots), user_(user) {
  if (n <= 0) throw Error("OdeSolver: the state size must be positive");
  if (rhs == nullptr) throw Error("OdeSolver: no right-hand side");
  if (n_roots < 0 || n_roots > kMaxRoots || (n_roots > 0 && roots == nullptr))
    throw Error("OdeSolver: between 0 and " + std::to_string(kMaxRoots) + " root functions, with a root callback if any");
  if (!(options.rtol > 0) || !(options.atol > 0))
    throw Error("OdeSolver: tolerances must be positive");
  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0) throw Error("OdeSolver: SUNContext_Create failed");
  ctx_ = ctx;
  N_Vector y = N_VNew_Serial(n, ctx);
  y_ = y;
  if (y != nullptr) {
    // CVODE's own vectors are clones of y and share its kernels.
    if (n == kStateSize) SerialKernels<kStateSize>::install(y);
    else SerialKernels<0>::install(y);
    N_VConst(0.0, y);
  }
  const bool adams = options.method == OdeOptions::Method::kAdams;
  void* mem = CVodeCreate(adams ? CV_ADAMS : CV_BDF, ctx);
  mem_ = mem;
  auto check = [this](int flag, const char* what) {
    if (flag < 0) {
      release();
      throw Error(std::string("OdeSolver: ") + what + " failed (CVODE flag " +
                  std::to_string(flag) + ")");
    }
  };
  if (y == nullptr || mem == nullptr) check(-1, "allocation");
  check(CVodeSetErrHandlerFn(mem, &OdeCallbacks::error, this), "CVodeSetErrHandlerFn");
  check(CVodeInit(mem, &OdeCallbacks::rhs, 0.0, y), "CVodeInit");
  check(CVodeSetUserData(mem, this), "CVodeSetUserData");
  check(CVodeSStolerances(mem, options.rtol, options.atol), "CVodeSStolerances");
  check(CVodeSetMaxNumSteps(mem, options.max_steps), "CVodeSetMaxNumSteps");
  if (options.max_step > 0) check(CVodeSetMaxStep(mem, options.max_step), "CVodeSetMaxStep");
  if (adams) {
    SUNNonlinearSolver nls = SUNNonlinSol_FixedPoint(y, 0, ctx);
    nls_ = nls;
    check(CVodeSetNonlinearSolver(mem, nls), "CVodeSetNonlinearSolver");
  } else {
    SUNMatrix A = SUNDenseMatrix(n, n, ctx);
    A_ = A;
    SUNLinearSolver ls = SUNLinSol_Dense(y, A, ctx);
    ls_ = ls;
    check(CVodeSetLinearSolver(mem, ls, A), "CVodeSetLinearSolver");
  }
  if (options.max_order > 0) check(CVodeSetMaxOrd(mem, options.max_order), "CVodeSetMaxOrd");
  if (n_roots > 0) check(CVodeRootInit(mem, n_roots, &OdeCallbacks::roots), "CVodeRootInit");
}

OdeSolver::~OdeSolver() { release(); }

void OdeSolver::release() noexcept {
  if (mem_ != nullptr) CVodeFree(&mem_);
  if (nls_ != nullptr) SUNNonlinSolFree(static_cast<SUNNonlinearSolver>(nls_));
  if (ls_ != nullptr) SUNLinSolFree(static_cast<SUNLinearSolver>(ls_));
  if (A_ != nullptr) SUNMatDestroy(static_cast<SUNMatrix>(A_));
  if (y_ != nullptr) N_VDestroy(static_cast<N_Vector>(y_));
  if (ctx_ != nullptr) {
    SUNContext ctx = static_cast<SUNContext>(ctx_);
    SUNContext_Free(&ctx);
  }
  mem_ = nls_ = ls_ = A_ = y_ = ctx_ = nullptr;
}

Status OdeSolver::reset(double t0, const double* x0) noexcept {
  N_Vector y = static_cast<N_Vector>(y_);
  std::memcpy(N_VGetArrayPointer(y), x0, sizeof(double) * n_);
  message_[0] = '\0';
  long v = 0;
  if (CVodeGetNumSteps(mem_, &v) == CV_SUCCESS) steps_before_ += v;
  if (CVodeGetNumRhsEvals(mem_, &v) == CV_SUCCESS) rhs_before_ += v;
  ++resets_;
  return CVodeReInit(mem_, t0, y) == CV_SUCCESS ? Status::kOk : Status::kSolverFailure;
}

Status OdeSolver::set_initial_step(double h) noexcept {
  return CVodeSetInitStep(mem_, h) == CV_SUCCESS ? Status::kOk : Status::kSolverFailure;
}

Status OdeSolver::set_error_weights(OdeWeights weights) noexcept {
  if (weights == nullptr) return Status::kSolverFailure;
  weights_ = weights;
  return CVodeWFtolerances(mem_, &OdeCallbacks::weights) == CV_SUCCESS ? Status::kOk : Status::kSolverFailure;
}

Status OdeSolver::set_root_direction(const int* directions) noexcept {
  int dir[kMaxRoots];
  for (int i = 0; i < n_roots_; ++i) dir[i] = directions[i];
  return CVodeSetRootDirection(mem_, dir) == CV_SUCCESS ? Status::kOk : Status::kSolverFailure;
}

Status OdeSolver::advance(double t_out, double* x, double t_stop, Result& r) noexcept {
  // Reset what an earlier root return left (field by field: a whole-struct copy costs a memcpy
  // per call on the simulator's path).
  if (r.root) std::fill(std::begin(r.roots_found), std::end(r.roots_found), 0);
  r.root = false;
  N_Vector y = static_cast<N_Vector>(y_);
  CVodeSetStopTime(mem_, t_stop > t_out ? t_stop : t_out);
  realtype t = 0.0;
  r.flag = CVode(mem_, t_out, y, &t, CV_NORMAL);
  r.t = t;
  std::memcpy(x, N_VGetArrayPointer(y), sizeof(double) * n_);
  if (r.flag < 0) return Status::kSolverFailure;
  if (r.flag == CV_ROOT_RETURN) {
    r.root = true;
    CVodeGetRootInfo(mem_, r.roots_found);  // n_roots_ <= kMaxRoots entries
  }
  return Status::kOk;
}

long OdeSolver::steps() const noexcept {
  long v = 0;
  CVodeGetNumSteps(mem_, &v);
  return steps_before_ + v;
}

long OdeSolver::rhs_evaluations() const noexcept {
  long v = 0;
  CVodeGetNumRhsEvals(mem_, &v);
  return rhs_before_ + v;
}

}  // namespace bipedpbc
