#include "bipedpbc/robot.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bipedpbc/errors.hpp"
#include "file_io.hpp"

namespace bipedpbc {
namespace {

using nlohmann::json;
constexpr const char* kFormat = "bipedpbc-robot";
constexpr int kFormatVersion = 1;
constexpr const char* kWhat = "robot description";

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

double number(const json& j, const std::string& where) {
  if (!j.is_number()) throw Error(where + " must be a number, got " + detail::printable(j.dump()));
  return j.get<double>();
}

std::string text(const json& j, const std::string& where) {
  if (!j.is_string()) throw Error(where + " must be a string");
  return j.get<std::string>();
}

// The keys of `j` must be among `allowed`, and every one of `required` must be there.
void check_keys(const json& j, const std::string& where, std::initializer_list<const char*> allowed,
                std::initializer_list<const char*> required) {
  if (!j.is_object()) throw Error(where + " must be an object");
  for (const auto& item : j.items()) {
    bool known = false;
    for (const char* a : allowed) known = known || item.key() == a;
    if (!known) throw Error("unknown key " + where + "." + detail::printable(item.key()));
  }
  for (const char* r : required)
    if (!j.contains(r)) throw Error(where + "." + r + " is missing");
}

Link read_link(const json& j, const std::string& where) {
  Link l;
  l.mass = number(j.at("mass"), where + ".mass");
  l.length = number(j.at("length"), where + ".length");
  l.com = number(j.at("com"), where + ".com");
  l.inertia = number(j.at("inertia"), where + ".inertia");
  return l;
}

std::vector<LegSegment> read_leg(const json& j, const std::string& where) {
  if (!j.is_array()) throw Error(where + " must be an array of links, hip to foot");
  std::vector<LegSegment> leg;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string at = where + "[" + std::to_string(i) + "]";
    check_keys(j[i], at, {"name", "joint", "mass", "length", "com", "inertia", "torque_limit"},
               {"name", "joint", "mass", "length", "com", "inertia", "torque_limit"});
    LegSegment s;
    s.name = text(j[i]["name"], at + ".name");
    s.joint = text(j[i]["joint"], at + ".joint");
    s.link = read_link(j[i], at);
    s.torque_limit = number(j[i]["torque_limit"], at + ".torque_limit");
    leg.push_back(s);
  }
  return leg;
}

// The rule `l` breaks, as "field value rule", or empty.
std::string link_problem(const Link& l, const std::string& where) {
  const std::string f[4] = {where + ".mass", where + ".length", where + ".com", where + ".inertia"};
  const char* const fields[4] = {f[0].c_str(), f[1].c_str(), f[2].c_str(), f[3].c_str()};
  const ParameterProblem p = check_link(l, fields);
  return p ? std::string(p.field) + " = " + fmt(p.value) + " is invalid: " + p.rule : std::string();
}

// Names become file keys, plot labels and C identifiers: printable ASCII only.
void check_name(const std::string& name, const std::string& where) {
  for (unsigned char ch : name)
    if (ch < 0x20 || ch >= 0x7f)
      throw Error(where + " \"" + detail::printable(name) + "\" holds a control or non-ASCII character");
}

json write_segment(const LegSegment& s) {
  return json{{"name", s.name},          {"joint", s.joint},        {"mass", s.link.mass},
              {"length", s.link.length}, {"com", s.link.com},       {"inertia", s.link.inertia},
              {"torque_limit", s.torque_limit}};
}

}  // namespace

namespace {
// The links both legs have (a description is validated to have equal legs; this keeps the
// accessors in bounds before that).
int paired(const RobotDescription& d) {
  return static_cast<int>(std::min(d.stance_leg.size(), d.swing_leg.size()));
}
}  // namespace

std::vector<std::string> RobotDescription::coordinate_names() const {
  std::vector<std::string> names;
  for (int e = 0; e < paired(*this); ++e) {
    names.push_back(stance_leg[e].joint);
    names.push_back(swing_leg[e].joint);
  }
  names.push_back("torso");
  return names;
}

std::vector<std::string> RobotDescription::link_names() const {
  std::vector<std::string> names;
  for (int p = leg_links() - 1; p >= 0; --p) names.push_back(stance_leg[p].name);
  names.push_back("torso");
  for (const LegSegment& s : swing_leg) names.push_back(s.name);
  return names;
}

std::vector<std::string> RobotDescription::point_names() const {
  std::vector<std::string> names{"stance_foot"};
  for (int e = leg_links() - 1; e >= 1; --e) names.push_back(stance_leg[e].joint);
  names.push_back("hip");
  names.push_back("torso_top");
  for (int e = 1; e < static_cast<int>(swing_leg.size()); ++e) names.push_back(swing_leg[e].joint);
  names.push_back("swing_foot");
  return names;
}

std::vector<double> RobotDescription::torque_limits() const {
  std::vector<double> limits;
  for (int e = 0; e < paired(*this); ++e) {
    limits.push_back(stance_leg[e].torque_limit);
    limits.push_back(swing_leg[e].torque_limit);
  }
  return limits;
}

double RobotDescription::total_mass() const noexcept {
  double m = torso.mass;
  for (const LegSegment& s : stance_leg) m += s.link.mass;
  for (const LegSegment& s : swing_leg) m += s.link.mass;
  return m;
}

void RobotDescription::validate() const {
  if (name.empty()) throw Error("robot name must not be empty");
  check_name(name, "robot name");
  if (std::string p = link_problem(torso, "torso"); !p.empty()) throw Error(p);
  const int k = leg_links();
  if (k < 1 || k > kMaxLegLinks)
    throw Error("legs.stance has " + std::to_string(k) + " links: this library models legs of 1 to " +
                std::to_string(kMaxLegLinks) + " links (3-, 5- and 7-link robots)");
  if (static_cast<int>(swing_leg.size()) != k)
    throw Error("legs.swing has " + std::to_string(swing_leg.size()) + " links and legs.stance " + std::to_string(k) +
                ": relabelling at impact swaps the legs, so they must be mirrors of each other");
  std::set<std::string> names{"torso", "hip", "torso_top", "stance_foot", "swing_foot"};
  for (int e = 0; e < k; ++e) {
    const LegSegment& st = stance_leg[e];
    const LegSegment& sw = swing_leg[e];
    for (const auto* s : {&st, &sw}) {
      const std::string at = std::string(s == &st ? "legs.stance[" : "legs.swing[") + std::to_string(e) + "]";
      if (std::string p = link_problem(s->link, at); !p.empty()) throw Error(p);
      if (!std::isfinite(s->torque_limit) || s->torque_limit <= 0 || s->torque_limit > 1e6)
        throw Error(at + ".torque_limit = " + fmt(s->torque_limit) +
                    " is invalid: must be a positive number (N m), at most 1e6");
      for (const std::string* n : {&s->name, &s->joint}) {
        if (n->empty()) throw Error(at + ": names must not be empty");
        check_name(*n, at + ": the name");
        if (!names.insert(*n).second)
          throw Error(at + ": the name \"" + detail::printable(*n) +
                      "\" is used twice (or is reserved: torso, hip, torso_top, stance_foot, swing_foot)");
      }
    }
    auto differs = [&](const char* field, double a, double b) {
      if (a != b)
        throw Error("legs.swing[" + std::to_string(e) + "]." + field + " = " + fmt(b) + " differs from legs.stance[" +
                    std::to_string(e) + "]." + field + " = " + fmt(a) +
                    ": relabelling at impact swaps the legs, so they must be mirrors of each other");
    };
    differs("mass", st.link.mass, sw.link.mass);
    differs("length", st.link.length, sw.link.length);
    differs("com", st.link.com, sw.link.com);
    differs("inertia", st.link.inertia, sw.link.inertia);
    differs("torque_limit", st.torque_limit, sw.torque_limit);
  }
  if (!std::isfinite(gravity) || gravity < 0 || gravity > kMaxGravity)
    throw Error("gravity = " + fmt(gravity) + " is invalid: must be >= 0 (m/s^2), at most 100");
  if (!std::isfinite(friction) || friction <= 0)
    throw Error("friction = " + fmt(friction) + " is invalid: must be a positive number");
  if (!std::isfinite(rotor_inertia) || rotor_inertia < 0)
    throw Error("rotor.inertia = " + fmt(rotor_inertia) + " is invalid: must be >= 0 (kg m^2)");
  if (!std::isfinite(gear_ratio) || gear_ratio <= 0)
    throw Error("rotor.gear_ratio = " + fmt(gear_ratio) + " is invalid: must be a positive number");
  // As in the parameter file: the joints see rotor.inertia * gear_ratio^2.
  const double reflected = rotor_inertia * gear_ratio * gear_ratio;
  if (!std::isfinite(reflected) || reflected > 1e6)
    throw Error("rotor.inertia * gear_ratio^2 = " + fmt(reflected) +
                " is invalid: the reflected inertia must be at most 1e6 kg m^2");
}

RobotDescription RobotDescription::from_json(const std::string& text_) {
  return detail::read_document(kWhat, [&] {
    const json j = detail::parse_document(text_, kWhat, kFormat, kFormatVersion);
    check_keys(j, "robot", {"format", "version", "name", "description", "torso", "legs", "actuated", "relabel",
                            "gravity", "friction", "rotor"},
               {"name", "torso", "legs", "actuated", "relabel", "gravity", "friction"});
    RobotDescription r;
    r.name = text(j["name"], "name");
    if (j.contains("description")) r.description = text(j["description"], "description");
    check_keys(j["torso"], "torso", {"mass", "length", "com", "inertia"}, {"mass", "length", "com", "inertia"});
    r.torso = read_link(j["torso"], "torso");
    check_keys(j["legs"], "legs", {"stance", "swing"}, {"stance", "swing"});
    r.stance_leg = read_leg(j["legs"]["stance"], "legs.stance");
    r.swing_leg = read_leg(j["legs"]["swing"], "legs.swing");
    r.gravity = number(j["gravity"], "gravity");
    r.friction = number(j["friction"], "friction");
    if (j.contains("rotor")) {
      check_keys(j["rotor"], "rotor", {"inertia", "gear_ratio"}, {"inertia", "gear_ratio"});
      r.rotor_inertia = number(j["rotor"]["inertia"], "rotor.inertia");
      r.gear_ratio = number(j["rotor"]["gear_ratio"], "rotor.gear_ratio");
    }
    r.validate();

    // What the library assumes, stated in the file so a reader sees it: every joint actuated
    // (the absolute orientation alone is not), and the relabelling pairs the legs' joints.
    const json& act = j["actuated"];
    if (!act.is_array()) throw Error("actuated must be an array of joint names");
    std::vector<std::string> joints = r.coordinate_names();
    joints.pop_back();  // "torso"
    std::set<std::string> listed;
    for (const json& a : act) {
      const std::string n = text(a, "actuated[]");
      if (std::find(joints.begin(), joints.end(), n) == joints.end())
        throw Error("actuated names \"" + detail::printable(n) + "\", which is not a joint of the legs");
      if (!listed.insert(n).second) throw Error("actuated lists \"" + detail::printable(n) + "\" twice");
    }
    for (const std::string& n : joints)
      if (!listed.count(n))
        throw Error("actuated must list every joint: \"" + detail::printable(n) +
                    "\" is missing (the robot's absolute orientation is its only unactuated coordinate)");
    const json& rel = j["relabel"];
    if (!rel.is_object()) throw Error("relabel must be an object: stance joint -> swing joint");
    for (const auto& item : rel.items()) {
      const std::string v = text(item.value(), "relabel." + detail::printable(item.key()));
      bool ok = false;
      for (int e = 0; e < r.leg_links(); ++e)  // validated: the legs have equal lengths
        ok = ok || (item.key() == r.stance_leg[e].joint && v == r.swing_leg[e].joint);
      if (!ok)
        throw Error("relabel." + detail::printable(item.key()) + " = \"" + detail::printable(v) +
                    "\": each stance joint must map to the swing joint at the same place in its leg");
    }
    for (const LegSegment& s : r.stance_leg)
      if (!rel.contains(s.joint)) throw Error("relabel." + detail::printable(s.joint) + " is missing");
    return r;
  });
}

RobotDescription RobotDescription::load(const std::string& path) {
  return detail::parse_file(path, kWhat, [](const std::string& t) { return from_json(t); });
}

std::string RobotDescription::to_json() const {
  json stance = json::array(), swing = json::array(), actuated = json::array(), relabel = json::object();
  for (const LegSegment& s : stance_leg) stance.push_back(write_segment(s));
  for (const LegSegment& s : swing_leg) swing.push_back(write_segment(s));
  for (int e = 0; e < paired(*this); ++e) relabel[stance_leg[e].joint] = swing_leg[e].joint;
  std::vector<std::string> joints = coordinate_names();
  joints.pop_back();
  for (const std::string& n : joints) actuated.push_back(n);
  json j{{"format", kFormat},
         {"version", kFormatVersion},
         {"name", name},
         {"torso", {{"mass", torso.mass}, {"length", torso.length}, {"com", torso.com}, {"inertia", torso.inertia}}},
         {"legs", {{"stance", stance}, {"swing", swing}}},
         {"actuated", actuated},
         {"relabel", relabel},
         {"gravity", gravity},
         {"friction", friction},
         {"rotor", {{"inertia", rotor_inertia}, {"gear_ratio", gear_ratio}}}};
  if (!description.empty()) j["description"] = description;
  return j.dump(2) + "\n";
}

void RobotDescription::save(const std::string& path) const { detail::write_file(path, to_json(), kWhat); }

RobotDescription RobotDescription::from_parameters(const Parameters& p) {
  p.validate();
  RobotDescription r;
  r.name = "rabbit";
  r.torso = p.torso;
  constexpr double kRabbitTorque = 150.0;  // N m, RABBIT's motors (Chevallereau et al. 2003)
  r.stance_leg = {{"stance_femur", "stance_hip", p.femur, kRabbitTorque},
                  {"stance_tibia", "stance_knee", p.tibia, kRabbitTorque}};
  r.swing_leg = {{"swing_femur", "swing_hip", p.femur, kRabbitTorque},
                 {"swing_tibia", "swing_knee", p.tibia, kRabbitTorque}};
  r.gravity = p.gravity;
  r.rotor_inertia = p.rotor_inertia;
  r.gear_ratio = p.gear_ratio;
  return r;
}

Parameters RobotDescription::parameters() const {
  if (leg_links() != 2)
    throw Error("robot '" + name + "' has " + std::to_string(dof()) +
                " links: Parameters describe five-link robots only");
  Parameters p;
  p.torso = torso;
  p.femur = stance_leg[0].link;
  p.tibia = stance_leg[1].link;
  p.gravity = gravity;
  p.rotor_inertia = rotor_inertia;
  p.gear_ratio = gear_ratio;
  p.validate();
  return p;
}

}  // namespace bipedpbc
