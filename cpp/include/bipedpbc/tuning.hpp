#pragma once
// Default gains of the reference controllers, derived from the gait so that every user (C++,
// Python, the FMU) gets the same numbers. docs/controllers.md explains the choice.
#include "bipedpbc/gait.hpp"

namespace bipedpbc {

/// Pole frequency of the default [6] (PassivityHzd) gains, rad/s.
inline constexpr double kPbcOmega = 200.0;

/// Reduced (output-space) inertia Mbar* = M_aa - M_au M_ua / M_uu (4 x 4, symmetrized), with M
/// the mass matrix at the gait's mid-step configuration q(theta), theta = (theta+ + theta-)/2, of
/// the robot the gait was designed for (gait.parameters). Throws Error for an invalid gait.
Mat4 mid_step_reduced_inertia(const Gait& gait);

struct PdGains {
  Mat4 Kp, Kd;
};
/// Gains of the [6] controller, Kp = omega^2 Mbar*, Kd = 2 omega Mbar*, so that near mid-step
/// Mbar ddy + Kd dy + Kp y = 0 has a double pole at -omega. Throws Error unless omega is
/// positive and finite.
PdGains pbc_gains(const Gait& gait, double omega = kPbcOmega);

}  // namespace bipedpbc
