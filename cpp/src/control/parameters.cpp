#include <cmath>

#include "bipedpbc/parameters.hpp"

namespace bipedpbc {

ParameterProblem check_link(const Link& l, const char* const fields[4]) noexcept {
  if (!std::isfinite(l.mass) || l.mass <= 0 || l.mass > kMaxMass)
    return {fields[0], l.mass, "must be a positive number (kg), at most 1e4"};
  if (!std::isfinite(l.length) || l.length <= 0 || l.length > kMaxLength)
    return {fields[1], l.length, "must be a positive number (m), at most 100"};
  if (!std::isfinite(l.com) || l.com < 0 || l.com > l.length)
    return {fields[2], l.com, "must lie on the link, in [0, length]"};
  if (!std::isfinite(l.inertia) || l.inertia < 0 || l.inertia > kMaxInertia)
    return {fields[3], l.inertia, "must be a non-negative number (kg m^2), at most 1e4"};
  return {};
}

ParameterProblem Parameters::check() const noexcept {
  static constexpr const char* kTorso[] = {"torso.mass", "torso.length", "torso.com", "torso.inertia"};
  static constexpr const char* kFemur[] = {"femur.mass", "femur.length", "femur.com", "femur.inertia"};
  static constexpr const char* kTibia[] = {"tibia.mass", "tibia.length", "tibia.com", "tibia.inertia"};
  if (const ParameterProblem p = check_link(torso, kTorso)) return p;
  if (const ParameterProblem p = check_link(femur, kFemur)) return p;
  if (const ParameterProblem p = check_link(tibia, kTibia)) return p;
  if (!std::isfinite(gravity) || gravity < 0 || gravity > kMaxGravity)
    return {"gravity", gravity, "must be a non-negative number (m/s^2), at most 100"};
  if (!std::isfinite(rotor_inertia) || rotor_inertia < 0)
    return {"rotor.inertia", rotor_inertia, "must be a non-negative number (kg m^2)"};
  if (!std::isfinite(gear_ratio) || gear_ratio <= 0) return {"rotor.gear_ratio", gear_ratio, "must be a positive number"};
  // The joints see rotor.inertia * gear_ratio^2: it must be a number the mass matrix can hold.
  const double reflected = rotor_inertia * gear_ratio * gear_ratio;
  if (!std::isfinite(reflected) || reflected > 1e6)
    return {"rotor.inertia * gear_ratio^2", reflected, "(the reflected inertia) must be at most 1e6 kg m^2"};
  return {};
}

}  // namespace bipedpbc
