#include "bipedpbc/parameters.hpp"

#include "file_io.hpp"

#include <cmath>
#include <sstream>
#include <nlohmann/json.hpp>

#include "bipedpbc/errors.hpp"
#include "bipedpbc/random.hpp"

namespace bipedpbc {
namespace {

using nlohmann::json;
constexpr const char* kFormat = "bipedpbc-parameters";
constexpr int kFormatVersion = 1;

void check_link(const Link& l, const std::string& name) {
  auto bad = [&](const std::string& field, double v, const std::string& rule) {
    std::ostringstream os;
    os << "parameter " << name << "." << field << " = " << v << " is invalid: " << rule;
    throw Error(os.str());
  };
  if (!std::isfinite(l.mass) || l.mass <= 0) bad("mass", l.mass, "must be a positive number (kg)");
  if (!std::isfinite(l.length) || l.length <= 0)
    bad("length", l.length, "must be a positive number (m)");
  if (!std::isfinite(l.com) || l.com < 0 || l.com > l.length)
    bad("com", l.com, "must lie on the link, in [0, length]");
  if (!std::isfinite(l.inertia) || l.inertia < 0)
    bad("inertia", l.inertia, "must be a non-negative number (kg m^2)");
}

double number(const json& j, const std::string& where) {
  if (!j.is_number()) throw Error("parameter " + where + " must be a number, got " + j.dump());
  return j.get<double>();
}

Link read_link(const json& j, const std::string& name) {
  if (!j.is_object()) throw Error("parameter " + name + " must be an object");
  Link l;
  for (const auto& [key, value] : j.items()) {
    if (key == "mass") l.mass = number(value, name + ".mass");
    else if (key == "length") l.length = number(value, name + ".length");
    else if (key == "com") l.com = number(value, name + ".com");
    else if (key == "inertia") l.inertia = number(value, name + ".inertia");
    else throw Error("unknown parameter " + name + "." + key);
  }
  for (const char* key : {"mass", "length", "com", "inertia"})
    if (!j.contains(key)) throw Error("parameter " + name + "." + key + " is missing");
  return l;
}

json write_link(const Link& l) {
  return json{{"mass", l.mass}, {"length", l.length}, {"com", l.com}, {"inertia", l.inertia}};
}

}  // namespace

const char* to_string(Uncertainty u) noexcept {
  switch (u) {
    case Uncertainty::kSigns: return "signs";
    case Uncertainty::kUniform: return "uniform";
  }
  return "unknown";
}

Uncertainty uncertainty_from_string(const std::string& name) {
  if (name == "signs") return Uncertainty::kSigns;
  if (name == "uniform") return Uncertainty::kUniform;
  throw Error("uncertainty distribution must be 'signs' or 'uniform', got '" + name + "'");
}

Parameters Parameters::perturbed(double fraction, std::uint64_t seed, Uncertainty distribution, bool lengths) const {
  if (!std::isfinite(fraction) || fraction < 0 || fraction >= 1)
    throw Error("uncertainty fraction must be in [0, 1), got " + std::to_string(fraction));
  if (distribution != Uncertainty::kSigns && distribution != Uncertainty::kUniform)
    throw Error("uncertainty distribution must be kSigns or kUniform, got " +
                std::to_string(static_cast<int>(distribution)));
  Parameters p = *this;
  SplitMix64 random(seed);
  auto draw = [&]() {
    const double unit = random.uniform();
    return distribution == Uncertainty::kSigns ? (unit < 0.5 ? -1.0 : 1.0) : 2.0 * unit - 1.0;
  };
  double* fields[] = {&p.torso.mass, &p.femur.mass, &p.tibia.mass, &p.torso.inertia, &p.femur.inertia,
                      &p.tibia.inertia, &p.torso.com, &p.femur.com, &p.tibia.com,
                      &p.torso.length, &p.femur.length, &p.tibia.length};
  const int n = lengths ? 12 : 9;
  for (int i = 0; i < n; ++i) *fields[i] *= 1.0 + fraction * draw();
  try {
    p.validate();
  } catch (const Error& e) {
    throw Error(std::string("perturbed parameters are invalid (") + e.what() + ")");
  }
  return p;
}

void Parameters::validate() const {
  check_link(torso, "torso");
  check_link(femur, "femur");
  check_link(tibia, "tibia");
  if (!std::isfinite(gravity) || gravity < 0)
    throw Error("parameter gravity must be a non-negative number (m/s^2), got " +
                std::to_string(gravity));
  if (!std::isfinite(rotor_inertia) || rotor_inertia < 0)
    throw Error("parameter rotor.inertia must be a non-negative number, got " +
                std::to_string(rotor_inertia));
  if (!std::isfinite(gear_ratio) || gear_ratio <= 0)
    throw Error("parameter rotor.gear_ratio must be a positive number, got " +
                std::to_string(gear_ratio));
  // The joints see rotor.inertia * gear_ratio^2: it must be a number the mass matrix can hold.
  const double reflected = rotor_inertia * gear_ratio * gear_ratio;
  if (!std::isfinite(reflected) || reflected > 1e6)
    throw Error("parameter rotor: the reflected inertia rotor.inertia * gear_ratio^2 = " + std::to_string(reflected) +
                " kg m^2 is not a plausible value (at most 1e6)");
}

Parameters Parameters::from_json(const std::string& text) {
  return detail::read_document("parameter file", [&] { return read_parameters(text); });
}

Parameters Parameters::read_parameters(const std::string& text) {
  const json j = detail::parse_document(text, "parameter file", kFormat, kFormatVersion);
  Parameters p;
  for (const auto& [key, value] : j.items()) {
    if (key == "description" && !value.is_string()) throw Error("parameter description must be a string");
    if (key == "format" || key == "version" || key == "description") continue;
    if (key == "torso") p.torso = read_link(value, "torso");
    else if (key == "femur") p.femur = read_link(value, "femur");
    else if (key == "tibia") p.tibia = read_link(value, "tibia");
    else if (key == "gravity") p.gravity = number(value, "gravity");
    else if (key == "rotor") {
      if (!value.is_object()) throw Error("parameter rotor must be an object");
      for (const auto& [rk, rv] : value.items()) {
        if (rk == "inertia") p.rotor_inertia = number(rv, "rotor.inertia");
        else if (rk == "gear_ratio") p.gear_ratio = number(rv, "rotor.gear_ratio");
        else throw Error("unknown parameter rotor." + rk);
      }
    } else {
      throw Error("unknown parameter " + key);
    }
  }
  for (const char* key : {"torso", "femur", "tibia", "gravity"})
    if (!j.contains(key)) throw Error(std::string("parameter ") + key + " is missing");
  p.validate();
  return p;
}

Parameters Parameters::load(const std::string& path) {
  return detail::parse_file(path, "parameter file", [](const std::string& text) { return from_json(text); });
}

std::string Parameters::to_json() const {
  const json j{{"format", kFormat},
               {"version", kFormatVersion},
               {"torso", write_link(torso)},
               {"femur", write_link(femur)},
               {"tibia", write_link(tibia)},
               {"gravity", gravity},
               {"rotor", {{"inertia", rotor_inertia}, {"gear_ratio", gear_ratio}}}};
  return j.dump(2) + "\n";
}

void Parameters::save(const std::string& path) const { detail::write_file(path, to_json(), "parameter file"); }

}  // namespace bipedpbc
