#include "bipedpbc/setup.hpp"

#include <cmath>

namespace bipedpbc {

MatU mid_step_reduced_inertia(const Gait& gait) {
  gait.validate();
  return mid_step_reduced_inertia(Model(gait.parameters), gait);
}

PdGains pbc_gains(const Gait& gait, double omega) {
  if (!std::isfinite(omega) || !(omega > 0))
    throw Error("pbc gains: omega must be a positive number (rad/s), got " + std::to_string(omega));
  const auto k = gains_by_rule<kActuated>(GainRule::kReducedInertiaPolePair, omega,
                                          [&] { return mid_step_reduced_inertia(gait); });
  return {k.first, k.second};
}

namespace {

void check_rate(double rate) {
  if (!std::isfinite(rate) || !(rate > 0))
    throw Error("controller tuning rate must be a positive number (1/s), got " + std::to_string(rate));
}

std::vector<ControllerSpec> make_registry() {
  std::vector<ControllerSpec> r;
  r.push_back({"ida-pbc", "the paper's IDA-PBC tracking controller v = v_c + v_t", {"R1", "R2"},
               "R1 = R2 = r I", GainRule::kScaledIdentity,
               [](const Model& m, const Gait& g, const Gains& k) -> std::unique_ptr<Controller> {
                 return std::make_unique<IdaPbc>(m, g, k.at("R1"), k.at("R2"));
               }});
  r.push_back({"pbc", "the passivity-based HZD controller of [6]", {"Kp", "Kd"},
               "Kp = omega^2 Mbar*, Kd = 2 omega Mbar* (Mbar*: reduced inertia at mid-step)",
               GainRule::kReducedInertiaPolePair,
               [](const Model& m, const Gait& g, const Gains& k) -> std::unique_ptr<Controller> {
                 return std::make_unique<PassivityHzd>(m, g, k.at("Kp"), k.at("Kd"));
               }});
  r.push_back({"io-lin", "HZD input-output linearization with PD", {"Kp", "Kd"},
               "Kp = omega^2 I, Kd = 2 omega I", GainRule::kPolePair,
               [](const Model& m, const Gait& g, const Gains& k) -> std::unique_ptr<Controller> {
                 return std::make_unique<IoLinearization>(m, g, k.at("Kp"), k.at("Kd"));
               }});
  r.push_back({"pd", "model-free PD on the virtual constraints (a baseline)", {"Kp", "Kd"},
               "Kp = omega^2 Mbar*, Kd = 2 omega Mbar* (as pbc)", GainRule::kReducedInertiaPolePair,
               [](const Model& m, const Gait& g, const Gains& k) -> std::unique_ptr<Controller> {
                 return std::make_unique<OutputPd>(m, g, k.at("Kp"), k.at("Kd"));
               }});
  return r;
}
}  // namespace

Gains ControllerSpec::gains_at(const Gait& gait, double rate) const {
  check_rate(rate);
  const auto k = gains_by_rule<kActuated>(rule, rate, [&] { return mid_step_reduced_inertia(gait); });
  return Gains{{gains[0], k.first}, {gains[1], k.second}};
}

const std::vector<ControllerSpec>& controller_registry() {
  static const std::vector<ControllerSpec> registry = make_registry();
  return registry;
}

const ControllerSpec& controller_spec(const std::string& name) {
  std::string known;
  for (const ControllerSpec& s : controller_registry()) {
    if (s.name == name) return s;
    known += (known.empty() ? "" : ", ") + s.name;
  }
  throw Error("unknown controller '" + name + "'; choose one of " + known);
}

Gains controller_gains(const std::string& name, const Gait& gait, double rate) {
  return controller_spec(name).gains_at(gait, rate);
}

std::unique_ptr<Controller> make_controller(const std::string& name, const Model& model, const Gait& gait,
                                            const Gains& gains) {
  const ControllerSpec& spec = controller_spec(name);
  Gains k = spec.gains_at(gait, kDefaultRate);
  for (const auto& [gain, value] : gains) {
    if (!k.count(gain)) {
      std::string names;
      for (const std::string& g : spec.gains) names += (names.empty() ? "" : ", ") + g;
      throw Error("controller " + name + " has no gain '" + gain + "'; its gains are " + names);
    }
    k[gain] = value;
  }
  return spec.make(model, gait, k);
}

// ---- the start of the case studies -----------------------------------------------------------

State orbit_state(const Model& model, const Gait& gait, double theta) {
  const GaitSample s = ZeroDynamics(model, gait).sample_at(theta);
  return {s.q, s.dq};
}

State off_orbit_state(const Model& model, const Gait& gait, const VecU& q_offset, double velocity_scale) {
  State x = orbit_state(model, gait, gait.theta_plus);
  x.q.head<kActuated>() += q_offset;
  x.dq *= velocity_scale;
  return x;
}

template <int N>
RobotGains<N> robot_gains(const std::string& name, const RobotModel<N>& model, const RobotGait<N>& gait, double rate) {
  const ControllerSpec& spec = controller_spec(name);  // an unknown name: the registry's error
  check_rate(rate);
  gait.validate();
  const auto k = gains_by_rule<N - 1>(spec.rule, rate, [&] { return mid_step_reduced_inertia(model, gait); });
  return {k.first, k.second};
}

template <int N>
RobotState<N> robot_orbit_state(const RobotModel<N>& model, const RobotGait<N>& gait, double theta) {
  const auto s = RobotZeroDynamics<N>(model, gait).sample_at(theta);
  return {s.q, s.dq};
}

template <int N>
RobotState<N> robot_off_orbit_state(const RobotModel<N>& model, const RobotGait<N>& gait, const VecN<N - 1>& q_offset,
                                    double velocity_scale) {
  RobotState<N> x = robot_orbit_state(model, gait, gait.theta_plus);
  x.q.template head<N - 1>() += q_offset;
  x.dq *= velocity_scale;
  return x;
}

#define BIPEDPBC_ROBOT_SETUP(N)                                                                                  \
  template RobotGains<N> robot_gains<N>(const std::string&, const RobotModel<N>&, const RobotGait<N>&, double); \
  template RobotState<N> robot_orbit_state<N>(const RobotModel<N>&, const RobotGait<N>&, double);               \
  template RobotState<N> robot_off_orbit_state<N>(const RobotModel<N>&, const RobotGait<N>&, const VecN<N - 1>&, double);
BIPEDPBC_ROBOT_SETUP(3)
BIPEDPBC_ROBOT_SETUP(5)
BIPEDPBC_ROBOT_SETUP(7)
#undef BIPEDPBC_ROBOT_SETUP

}  // namespace bipedpbc
