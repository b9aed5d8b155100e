#pragma once
// Errors. Exceptions are for set-up and invalid arguments only. The real-time path (control
// step, right-hand side, impact map) has one convention: a function returns a Status and writes
// its results into an output argument, which is usable only when the Status is kOk.
#include <stdexcept>
#include <string>

namespace bipedpbc {

/// Thrown at set-up: invalid parameters, gains, files or arguments. The message names what is wrong.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Outcome of a real-time or numerical routine that must not throw.
enum class Status {
  kOk = 0,
  kNotPositiveDefinite,  ///< a matrix that must be SPD was not (e.g. a corrupt mass matrix)
  kNotFinite,            ///< an input or result contained NaN or Inf
  kSolverFailure,        ///< the ODE solver returned an error flag
  kUserLawFailed,        ///< a control law written outside the library (e.g. in Python) failed
};

const char* to_string(Status s) noexcept;

}  // namespace bipedpbc
