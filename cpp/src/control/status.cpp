#include "bipedpbc/status.hpp"

namespace bipedpbc {

const char* to_string(Status s) noexcept {
  // In the order of the enum; the last one is kNotInitialized.
  static constexpr const char* kWords[] = {"ok", "matrix not positive definite", "not finite", "solver failure",
                                           "the user-defined control law failed", "invalid argument",
                                           "control law not initialized"};
  static_assert(sizeof kWords / sizeof *kWords == static_cast<unsigned>(Status::kNotInitialized) + 1);
  const auto i = static_cast<unsigned>(s);
  return i < sizeof kWords / sizeof *kWords ? kWords[i] : "unknown status";
}

}  // namespace bipedpbc
