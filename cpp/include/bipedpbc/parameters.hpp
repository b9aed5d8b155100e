#pragma once
// Physical parameters of a planar five-link biped with point feet: a torso and two identical
// legs (femur + tibia). RABBIT (Chevallereau et al. 2003) is the default set.
// The embedded core (bipedpbc::control) defines the struct and check(); the members that take
// or give text (files, validate's messages, perturbed) belong to the full library.
#include <cstdint>
#include <string>

namespace bipedpbc {

/// One rigid link. `com` is the distance from the link's proximal joint to its centre of mass:
/// hip -> CoM for the torso (upward) and the femur (downward); knee -> CoM for the tibia.
struct Link {
  double mass = 0;     ///< kg, > 0
  double length = 0;   ///< m, > 0
  double com = 0;      ///< m, in [0, length]
  double inertia = 0;  ///< kg m^2 about the CoM, >= 0

  bool operator==(const Link& o) const noexcept {
    return mass == o.mass && length == o.length && com == o.com && inertia == o.inertia;
  }
};

/// How the relative errors s_i of a perturbed parameter set are drawn.
enum class Uncertainty {
  kSigns = 1,    ///< "signs": s_i = +1 or -1 with equal probability: every parameter off by exactly the fraction
  kUniform = 2,  ///< "uniform": s_i uniform in [-1, 1]
};
/// "signs" or "uniform".
const char* to_string(Uncertainty u) noexcept;
/// The distribution called `name`; throws Error naming the choices.
Uncertainty uncertainty_from_string(const std::string& name);

/// The first field that breaks its rule (field == nullptr: every field is valid).
struct ParameterProblem {
  const char* field = nullptr;  ///< e.g. "torso.mass"
  double value = 0.0;           ///< its value
  const char* rule = nullptr;   ///< e.g. "must be a positive number (kg)"
  explicit operator bool() const noexcept { return field != nullptr; }
};

// The physical range a description may take (docs/files.md): beyond it the terms of the model
// overflow or lose every digit (a mass of 1e300 ends in NaN accelerations).
inline constexpr double kMaxMass = 1e4;      ///< kg, per link
inline constexpr double kMaxLength = 100.0;  ///< m, per link
inline constexpr double kMaxInertia = 1e4;   ///< kg m^2, per link about its CoM
inline constexpr double kMaxGravity = 100.0; ///< m/s^2

/// The first field of a link that breaks its rule; fields names mass, length, com, inertia.
ParameterProblem check_link(const Link& link, const char* const fields[4]) noexcept;

struct Parameters {
  Link torso{12.0, 0.625, 0.24, 1.33};
  Link femur{6.8, 0.4, 0.11, 0.47};
  Link tibia{3.2, 0.4, 0.24, 0.20};
  double gravity = 9.81;        ///< m/s^2, >= 0
  double rotor_inertia = 0.0;   ///< kg m^2 of each joint rotor (0: rotors ignored, the default)
  double gear_ratio = 50.0;     ///< reflected rotor inertia = rotor_inertia * gear_ratio^2

  /// RABBIT's parameters (the defaults above).
  static Parameters rabbit() noexcept { return Parameters{}; }

  /// The rules every parameter set must meet (positive masses and lengths, CoM on its link,
  /// non-negative inertias, finite values, a plausible reflected rotor inertia): the first broken one.
  ParameterProblem check() const noexcept;
  /// Throws Error naming the first invalid field (check()'s problem, as a sentence).
  void validate() const;

  double total_mass() const noexcept { return torso.mass + 2 * (femur.mass + tibia.mass); }
  /// Every field equal: two models built from them compute the same bits.
  bool operator==(const Parameters& o) const noexcept {
    return torso == o.torso && femur == o.femur && tibia == o.tibia && gravity == o.gravity &&
           rotor_inertia == o.rotor_inertia && gear_ratio == o.gear_ratio;
  }
  bool operator!=(const Parameters& o) const noexcept { return !(*this == o); }

  /// The uncertainty protocol (docs/uncertainty.md): every mass, inertia and CoM distance (and,
  /// with `lengths`, every link length) is scaled by (1 + fraction * s_i), s_i drawn in that fixed
  /// order from a splitmix64 stream seeded with `seed`, so C++, Python and the FMU agree bit for
  /// bit. fraction in [0, 1). Throws Error if the result is invalid (e.g. a CoM off its link).
  Parameters perturbed(double fraction, std::uint64_t seed, Uncertainty distribution = Uncertainty::kSigns,
                       bool lengths = false) const;

  /// Reads a parameter file (JSON, format "bipedpbc-parameters" version 1; see docs/files.md).
  /// Throws Error on an unreadable, malformed or invalid file.
  static Parameters load(const std::string& path);
  /// Every error is an Error naming what is wrong (and the line and column for malformed JSON).
  static Parameters from_json(const std::string& text);
  std::string to_json() const;
  /// Writes the file whole or not at all (Error naming the cause, the old file kept).
  void save(const std::string& path) const;

 private:
  static Parameters read_parameters(const std::string& text);
};

}  // namespace bipedpbc
