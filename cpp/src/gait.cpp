#include "bipedpbc/gait.hpp"
#include "bipedpbc/robot_gait.hpp"

#include "file_io.hpp"
#include "mass_check.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <nlohmann/json.hpp>

namespace bipedpbc {
namespace {

using nlohmann::json;
constexpr const char* kFormat = "bipedpbc-gait";
constexpr int kFormatVersion = 1;
double number(const json& j, const char* key) {
  if (!j.contains(key)) throw Error(std::string("gait file: \"") + key + "\" is missing");
  if (!j[key].is_number()) throw Error(std::string("gait file: \"") + key + "\" must be a number");
  return j[key].get<double>();
}


// The fields both gait kinds share: the constraints with R rows, the design metadata. The robot
// is "parameters" (RABBIT's form, Gait) or "robot" (a robot description, RobotGait).
template <class G>
void read_fields(const json& j, int rows, const char* robot_key, G& g) {
  for (const auto& item : j.items()) {
    static const char* known[] = {"format", "version", "description", "alpha", "theta_plus", "theta_minus",
                                  "period", "step_length", "parameters", "robot", "design"};
    if (std::find(std::begin(known), std::end(known), item.key()) == std::end(known))
      throw Error("gait file: unknown key \"" + item.key() + "\"");
  }
  const bool has_parameters = j.contains("parameters"), has_robot = j.contains("robot");
  if (has_parameters && has_robot) throw Error("gait file: give \"parameters\" or \"robot\", not both");
  const bool other_kind = robot_key == std::string("parameters") ? has_robot : has_parameters;
  if (!j.contains(robot_key) || !j[robot_key].is_object())
    throw Error(std::string("gait file: \"") + robot_key + "\" (the robot model) must be an object" +
                (other_kind ? std::string(" (this file gives \"") + (has_robot ? "robot\": load it as a RobotGait)"
                                                                                : "parameters\": load it as a Gait)")
                            : std::string()));
  const std::string shape = std::to_string(rows) + " x 7 array (rows: the actuated joints, columns alpha_0..alpha_6)";
  if (!j.contains("alpha") || !j["alpha"].is_array() || static_cast<int>(j["alpha"].size()) != rows)
    throw Error("gait file: \"alpha\" must be a " + shape);
  for (int r = 0; r < rows; ++r) {
    const json& row = j["alpha"][r];
    if (!row.is_array() || row.size() != 7)
      throw Error("gait file: \"alpha\" row " + std::to_string(r) + " must hold 7 numbers");
    for (int c = 0; c < 7; ++c) {
      if (!row[c].is_number()) throw Error("gait file: \"alpha\" entries must be numbers");
      g.alpha(r, c) = row[c].get<double>();
    }
  }
  g.theta_plus = number(j, "theta_plus");
  g.theta_minus = number(j, "theta_minus");
  g.period = number(j, "period");
  g.step_length = number(j, "step_length");
  if (j.contains("description") && !j["description"].is_string())
    throw Error("gait file: \"description\" must be a string");
  g.description = j.value("description", std::string());
  if (j.contains("design") && !j["design"].is_object()) throw Error("gait file: \"design\" must be an object");
  if (j.contains("design")) g.design_json = j["design"].dump();
}

template <class G>
std::string write_fields(const G& g, const char* robot_key, const std::string& robot_json) {
  json a = json::array();
  for (int r = 0; r < g.alpha.rows(); ++r) {
    json row = json::array();
    for (int c = 0; c < 7; ++c) row.push_back(g.alpha(r, c));
    a.push_back(row);
  }
  json j{{"format", kFormat},
         {"version", kFormatVersion},
         {"description", g.description},
         {"alpha", a},
         {"theta_plus", g.theta_plus},
         {"theta_minus", g.theta_minus},
         {"period", g.period},
         {"step_length", g.step_length},
         {robot_key, json::parse(robot_json)},
         {"design", json::parse(g.design_json)}};
  return j.dump(2) + "\n";
}

template <class G>
void validate_fields(const G& g) {
  switch (g.check()) {
    case ConstraintProblem::kNone: break;
    case ConstraintProblem::kAlphaNotFinite: throw Error("gait: alpha contains NaN or Inf");
    case ConstraintProblem::kThetaNotFinite: throw Error("gait: theta_plus and theta_minus must be finite");
    case ConstraintProblem::kThetaNotIncreasing:
      throw Error("gait: theta_minus (" + std::to_string(g.theta_minus) + ") must be greater than theta_plus (" +
                  std::to_string(g.theta_plus) + "): theta increases over a forward step");
    case ConstraintProblem::kNotRelabelled:
      throw Error("gait: alpha_0 is not the relabelled alpha_6 (mismatch " + std::to_string(g.relabel_mismatch()) +
                  " rad): the post-impact configuration would be off the gait");
  }
  if (!std::isfinite(g.period) || g.period < 0) throw Error("gait: period must be a non-negative number");
  if (!std::isfinite(g.step_length) || g.step_length < 0)
    throw Error("gait: step_length must be a non-negative number");
}

template <class M, class G>
void check_fit(const M& model, const G& g, double tol) {
  g.validate();
  const auto end = manifold_point(model, g, g.theta_minus);
  const double foot_z = model.swing_foot(end.q).y();
  if (std::abs(foot_z) > tol)
    throw Error("gait does not fit the model: swing foot height at theta_minus is " + std::to_string(foot_z) +
                " m, not 0");
  const double th_plus = model.theta(M::relabel(end.q));
  if (std::abs(th_plus - g.theta_plus) > tol)
    throw Error("gait does not fit the model: theta of the relabelled pre-impact configuration is " +
                std::to_string(th_plus) + ", theta_plus is " + std::to_string(g.theta_plus));
  // The models check M at two configurations; with several links of no inertia M can also lose
  // rank where they line up, so the gait's own configurations are checked too.
  for (int i = 0; i <= 20; ++i) {
    const double theta = g.theta_plus + (g.theta_minus - g.theta_plus) * i / 20.0;
    detail::require_positive_mass_matrix(model.mass_matrix(manifold_point(model, g, theta).q),
                                         "gait does not fit the model at theta = " + std::to_string(theta));
  }
}

void set_robot(Gait& g, const Model& model) { g.parameters = model.parameters(); }
template <int N>
void set_robot(RobotGait<N>& g, const RobotModel<N>& model) { g.robot = model.description(); }

// The hybrid-invariant gait of make_invariant_gait, for Model and for RobotModel<N>.
template <class G, class M, class Free>
G invariant_gait(const M& model, const Free& free) {
  constexpr int R = M::kDof - 1;
  if (!free.allFinite()) throw Error("gait design: free coefficients contain NaN or Inf");
  G g;
  set_robot(g, model);
  g.alpha.template rightCols<kBezierDegree - 1>() = free;
  // q- : rotate the robot about the stance foot until the swing foot lies on the ground ahead.
  VecN<M::kDof> q;
  q << free.col(4), 0.0;
  const Vec2 foot = model.swing_foot(q);  // at q_torso = 0
  if (foot.norm() < 1e-6) throw Error("gait design: the feet coincide at the end of the step");
  q[R] = M_PI / 2 - std::atan2(foot.x(), foot.y());
  q[R] = std::remainder(q[R], 2 * M_PI);
  g.theta_minus = model.theta(q);
  g.theta_plus = model.theta(M::relabel(q));
  if (!(g.theta_minus > g.theta_plus))
    throw Error("gait design: theta- <= theta+ at the impact configuration (the step would go backward)");
  g.step_length = foot.norm();
  g.alpha.col(0) = relabel_actuated<R>(free.col(4));
  g.alpha.col(1) = g.alpha.col(0);  // placeholder: alpha_1 does not affect h_d'(theta-)
  // Impact of the manifold velocity at theta- (per unit dtheta-); h_d'(theta+) must match it.
  const auto end = manifold_point(model, g, g.theta_minus);
  typename M::Impact imp;
  const Status s = model.impact(end.q, end.dq, imp);
  const double dtheta_plus = model.theta_gradient(imp.q_plus).dot(imp.dq_plus);
  if (s != Status::kOk || !(std::abs(dtheta_plus) > 1e-9))
    throw Error("gait design: the impact stops theta (no post-impact velocity along the gait)");
  const double span = g.theta_minus - g.theta_plus;
  g.alpha.col(1) = g.alpha.col(0) + (span / 6.0) * imp.dq_plus.template head<R>() / dtheta_plus;
  return g;
}
}  // namespace

void Gait::validate() const {
  validate_fields(*this);
  parameters.validate();
}

void Gait::check_against(const Model& model, double tol) const { check_fit(model, *this, tol); }

Gait make_invariant_gait(const Model& model, const FreeCoefficients& free) {
  return invariant_gait<Gait>(model, free);
}

Gait Gait::from_json(const std::string& text) {
  return detail::read_document("gait file", [&] { return read_gait(text); });
}

Gait Gait::read_gait(const std::string& text) {
  const json j = detail::parse_document(text, "gait file", kFormat, kFormatVersion);
  Gait g;
  read_fields(j, kActuated, "parameters", g);
  g.parameters = Parameters::from_json(j["parameters"].dump());
  g.validate();
  return g;
}

std::string Gait::to_json() const { return write_fields(*this, "parameters", parameters.to_json()); }

Gait Gait::load(const std::string& path) {
  return detail::parse_file(path, "gait file", [](const std::string& text) { return from_json(text); });
}

void Gait::save(const std::string& path) const { detail::write_file(path, to_json(), "gait file"); }

// ---- RobotGait -------------------------------------------------------------------------------

template <int N>
void RobotGait<N>::validate() const {
  validate_fields(*this);
  if (robot.dof() != N)
    throw Error("gait: its robot has " + std::to_string(robot.dof()) + " coordinates, not " + std::to_string(N));
  robot.validate();
}

template <int N>
void RobotGait<N>::check_against(const RobotModel<N>& model, double tol) const {
  check_fit(model, *this, tol);
}

template <int N>
RobotGait<N> RobotGait<N>::from_json(const std::string& text) {
  return detail::read_document("gait file", [&] {
    const json j = detail::parse_document(text, "gait file", kFormat, kFormatVersion);
    RobotGait g;
    if (j.contains("robot") && j["robot"].is_object()) g.robot = RobotDescription::from_json(j["robot"].dump());
    if (j.contains("robot") && g.robot.dof() != N)
      throw Error("gait file: its robot has " + std::to_string(g.robot.dof()) + " coordinates, not " +
                  std::to_string(N));
    read_fields(j, N - 1, "robot", g);
    g.validate();
    return g;
  });
}

template <int N>
std::string RobotGait<N>::to_json() const {
  return write_fields(*this, "robot", robot.to_json());
}

template <int N>
RobotGait<N> RobotGait<N>::load(const std::string& path) {
  return detail::parse_file(path, "gait file", [](const std::string& text) { return from_json(text); });
}

template <int N>
void RobotGait<N>::save(const std::string& path) const {
  detail::write_file(path, to_json(), "gait file");
}

template <int N>
RobotGait<N> make_invariant_gait(const RobotModel<N>& model, const typename RobotGait<N>::Free& free) {
  return invariant_gait<RobotGait<N>>(model, free);
}

int gait_file_dof(const std::string& text) {
  return detail::read_document("gait file", [&] {
    const json j = detail::parse_document(text, "gait file", kFormat, kFormatVersion);
    if (j.contains("robot") && j["robot"].is_object()) return RobotDescription::from_json(j["robot"].dump()).dof();
    if (j.contains("parameters") && !j.contains("robot")) return 0;
    throw Error("gait file: the robot is missing: give \"robot\" (a robot description object) or \"parameters\" "
                "(RABBIT's form)");
  });
}

int gait_file_dof_at(const std::string& path) {
  return detail::parse_file(path, "gait file", [](const std::string& text) { return gait_file_dof(text); });
}

template struct RobotGait<3>;
template struct RobotGait<5>;
template struct RobotGait<7>;
template RobotGait<3> make_invariant_gait<3>(const RobotModel<3>&, const RobotGait<3>::Free&);
template RobotGait<5> make_invariant_gait<5>(const RobotModel<5>&, const RobotGait<5>::Free&);
template RobotGait<7> make_invariant_gait<7>(const RobotModel<7>&, const RobotGait<7>::Free&);

}  // namespace bipedpbc
