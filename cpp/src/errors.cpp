#include "bipedpbc/errors.hpp"

namespace bipedpbc {

const char* to_string(Status s) noexcept {
  // In the order of the enum; the last one is kUserLawFailed.
  static constexpr const char* kWords[] = {"ok", "matrix not positive definite", "not finite", "solver failure",
                                           "the user-defined control law failed"};
  static_assert(sizeof kWords / sizeof *kWords == static_cast<unsigned>(Status::kUserLawFailed) + 1);
  const auto i = static_cast<unsigned>(s);
  return i < sizeof kWords / sizeof *kWords ? kWords[i] : "unknown status";
}

}  // namespace bipedpbc
