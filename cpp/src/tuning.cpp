#include "bipedpbc/tuning.hpp"

#include <cmath>
#include <string>

namespace bipedpbc {

Mat4 mid_step_reduced_inertia(const Gait& gait) {
  gait.validate();
  const Model model(gait.parameters);
  const Vec5 q = manifold_point(model, gait, 0.5 * (gait.theta_plus + gait.theta_minus)).q;
  const Mat5 M = model.mass_matrix(q);
  // Element by element, in the operation order of the Python reference (simulation.pbc_gains),
  // so both give the same bits.
  Mat4 reduced;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) reduced(i, j) = M(i, j) - M(i, 4) * M(4, j) / M(4, 4);
  Mat4 sym;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) sym(i, j) = 0.5 * (reduced(i, j) + reduced(j, i));
  return sym;
}

PdGains pbc_gains(const Gait& gait, double omega) {
  if (!std::isfinite(omega) || !(omega > 0))
    throw Error("pbc gains: omega must be a positive number (rad/s), got " + std::to_string(omega));
  const Mat4 mbar = mid_step_reduced_inertia(gait);
  return {(omega * omega) * mbar, (2.0 * omega) * mbar};
}

}  // namespace bipedpbc
