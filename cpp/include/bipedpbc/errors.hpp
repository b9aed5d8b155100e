#pragma once
// Errors of the full library. Exceptions are for set-up and invalid arguments only; the
// real-time path returns a Status (status.hpp). The embedded core (bipedpbc::control) never
// throws: its set-up returns a Status too.
#include <stdexcept>
#include <string>

#include "bipedpbc/status.hpp"

namespace bipedpbc {

/// Thrown at set-up: invalid parameters, gains, files or arguments. The message names what is wrong.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace bipedpbc
