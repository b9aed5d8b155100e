#pragma once
// The one error convention of the control path (and of everything in bipedpbc::control): a
// function returns a Status and writes its results into an output argument, usable only when
// the Status is kOk. No exceptions, no allocation.

namespace bipedpbc {

/// Outcome of a real-time or numerical routine, or of a noexcept set-up (init).
enum class Status {
  kOk = 0,
  kNotPositiveDefinite,  ///< a matrix that must be SPD was not (a gain, a corrupt mass matrix)
  kNotFinite,            ///< an input or result contained NaN or Inf
  kSolverFailure,        ///< the ODE solver returned an error flag
  kUserLawFailed,        ///< a control law written outside the library (e.g. in Python) failed
  kInvalidArgument,      ///< set-up refused: invalid parameters, gait or gain (not symmetric)
  kNotInitialized,       ///< a control law used before a successful init()
};

const char* to_string(Status s) noexcept;

}  // namespace bipedpbc
