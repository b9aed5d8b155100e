#pragma once
// A thin RAII wrapper of SUNDIALS CVODE for x' = f(t, x) with optional root functions g(t, x).
// Everything is allocated at construction; with the Adams method reset() and advance() allocate
// nothing (BDF's difference-quotient Jacobian makes CVODE clone vectors during a step). Neither
// throws: they report CVODE's outcome as a Status plus its raw flag. At most kMaxRoots root functions.
#include "bipedpbc/errors.hpp"

namespace bipedpbc {

/// f(t, x, dx, user): write dx = f(t, x). Return 0 on success, > 0 for a recoverable failure
/// (CVODE retries with a smaller step), < 0 to stop the integration.
using OdeRhs = int (*)(double t, const double* x, double* dx, void* user) noexcept;
/// g(t, x, out, user): write the root functions out[0..n_roots-1]. Same return convention.
using OdeRoots = int (*)(double t, const double* x, double* out, void* user) noexcept;
/// w(t, x, weights, user): CVODE's error weights for the state x at the current time t (a step is
/// accepted when the weighted RMS norm of its error estimate is below 1). Return 0, or non-zero if
/// the weights cannot be formed.
using OdeWeights = int (*)(double t, const double* x, double* weights, void* user) noexcept;

struct OdeOptions {
  enum class Method { kAdams, kBdf };
  Method method = Method::kAdams;  ///< Adams + fixed-point iteration (non-stiff), or BDF + dense Newton
  double rtol = 1e-10;
  double atol = 1e-10;
  long max_steps = 100000;         ///< internal steps per advance() call
  double max_step = 0.0;           ///< 0: no limit
  int max_order = 0;               ///< 0: CVODE's default (12 for Adams, 5 for BDF)
};

/// Root functions an OdeSolver takes at the most (a seven-link robot's simulator has 10).
inline constexpr int kMaxRoots = 16;

class OdeSolver {
 public:
  /// Throws Error if CVODE cannot be set up (bad sizes or tolerances).
  OdeSolver(int n, OdeRhs rhs, void* user, const OdeOptions& options = {}, int n_roots = 0,
            OdeRoots roots = nullptr);
  ~OdeSolver();
  OdeSolver(const OdeSolver&) = delete;
  OdeSolver& operator=(const OdeSolver&) = delete;

  /// Restarts the integration at (t0, x0) (multistep history is dropped).
  Status reset(double t0, const double* x0) noexcept;
  /// First step size after the next reset() (0: CVODE estimates it, at the cost of extra
  /// right-hand-side evaluations).
  Status set_initial_step(double h) noexcept;
  /// Replaces the weights 1 / (rtol |x_i| + atol) of the tolerances by the caller's (for a
  /// state that is an offset of the physical one).
  Status set_error_weights(OdeWeights weights) noexcept;
  /// Root directions: +1 only rising, -1 only falling, 0 both (default).
  Status set_root_direction(const int* directions) noexcept;

  struct Result {
    int flag = 0;          ///< CVODE's return flag (0 success, 2 root found, < 0 failure)
    double t = 0.0;        ///< time reached
    bool root = false;     ///< stopped at a root of g
    int roots_found[kMaxRoots] = {0};  ///< CVodeGetRootInfo when root (all 0 otherwise)
  };
  /// Integrates towards t_out without stepping past t_stop (>= t_out; default t_out); x receives
  /// the state at the time reached, interpolated when CVODE stepped beyond t_out. A stop time
  /// only where the right-hand side changes lets a caller ask for states in between without
  /// cutting CVODE's steps short. kSolverFailure when CVODE fails (r.flag says why).
  Status advance(double t_out, double* x, double t_stop, Result& r) noexcept;
  Status advance(double t_out, double* x, Result& r) noexcept { return advance(t_out, x, t_out, r); }

  /// Cumulative counters since construction (CVODE's own restart at each reset()).
  long steps() const noexcept;
  long rhs_evaluations() const noexcept;
  long resets() const noexcept { return resets_; }  ///< reset() calls (each restarts at order 1)
  /// The last message CVODE reported (empty if none).
  const char* last_message() const noexcept { return message_; }

  int size() const noexcept { return n_; }

 private:
  void release() noexcept;
  int n_;
  int n_roots_;
  OdeRhs rhs_;
  OdeRoots roots_;
  OdeWeights weights_ = nullptr;
  void* user_;
  void* ctx_ = nullptr;   // SUNContext
  void* mem_ = nullptr;   // CVODE memory
  void* y_ = nullptr;     // N_Vector
  void* nls_ = nullptr;   // SUNNonlinearSolver
  void* A_ = nullptr;     // SUNMatrix (BDF)
  void* ls_ = nullptr;    // SUNLinearSolver (BDF)
  long steps_before_ = 0, rhs_before_ = 0;  // counts of the runs before the last reset
  long resets_ = 0;
  char message_[256] = {0};
  friend struct OdeCallbacks;
};

}  // namespace bipedpbc
