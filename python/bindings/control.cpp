// Bindings of the controllers and the hybrid simulator.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <type_traits>
#include <vector>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "bipedpbc/simulator.hpp"
#include "bipedpbc/setup.hpp"
#include "convert.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace bipedpbc::bindings {
namespace {

using py_convert::vec_q;

/// A gain given as a scalar k (meaning k I) or a matrix. Values are validated by the controller
/// (bipedpbc.Error naming the gain), shapes here.
MatU gain(const py::handle& obj, const std::string& name) {
  if (py::isinstance<py::float_>(obj) || py::isinstance<py::int_>(obj)) return obj.cast<double>() * MatU::Identity();
  return py_convert::matrix(obj, name.c_str(), kActuated, kActuated, false);
}

Gains gains_from(const py::dict& d) {
  Gains g;
  for (const auto& [key, value] : d) {
    const std::string name = py::str(key);
    g[name] = gain(value, name);
  }
  return g;
}

py::dict gains_to_dict(const Gains& g) {
  py::dict d;
  for (const auto& [name, value] : g) d[py::str(name)] = value;
  return d;
}

/// The trampoline that lets a Python class be a control law: its compute() calls the subclass's
/// torque(q, dq) (and lyapunov(q, dq) if it defines one), with the GIL held, and fills the
/// outputs y, dy from the controller's model and gait. An exception in the Python code becomes
/// kUserLawFailed (the simulator ends the run with it) and is kept to be re-raised when the
/// simulation returns to Python.
class PyController final : public Controller {
 public:
  PyController(const Model& model, const Gait& gait, std::string name)
      : Controller(gait), model_(model), name_(std::move(name)) {}
  const Model& model() const noexcept override { return model_; }

  Status compute(const VecQ& q, const VecQ& dq, ControlOutput& out) const noexcept override {
    py::gil_scoped_acquire gil;
    try {
      const py::function torque = py::get_override(static_cast<const Controller*>(this), "torque");
      if (!torque) throw py::type_error("a Python controller must define torque(self, q, dq)");
      out = ControlOutput{};
      out.u = py_convert::vec_u(torque(q, dq), "the torque returned by torque()");
      VecU hd, dhd, ddhd;
      constraint_outputs(gait(), q, dq, model_.terms(q, dq, ModelTerms::kTheta), out, hd, dhd, ddhd);
      if (const py::function lyapunov = py::get_override(static_cast<const Controller*>(this), "lyapunov"))
        out.lyapunov = py_convert::scalar(lyapunov(q, dq), "the value returned by lyapunov()");
      return Status::kOk;
    } catch (py::error_already_set& e) {
      error_ = std::make_shared<py::error_already_set>(std::move(e));
    } catch (py::builtin_exception& e) {  // our own argument checks (ValueError, TypeError)
      e.set_error();
      error_ = std::make_shared<py::error_already_set>();
    } catch (const std::exception& e) {
      error_ = std::make_shared<py::error_already_set>((PyErr_SetString(PyExc_RuntimeError, e.what()), py::error_already_set()));
    }
    return Status::kUserLawFailed;
  }
  const char* name() const noexcept override { return name_.c_str(); }

  /// Re-raises (and forgets) the exception of a failed compute(). Call with the GIL held.
  void rethrow() const {
    if (!error_) return;
    const std::shared_ptr<py::error_already_set> e = std::move(error_);
    error_.reset();
    throw *e;
  }

 private:
  Model model_;
  std::string name_;
  mutable std::shared_ptr<py::error_already_set> error_;  // only touched with the GIL held
};

void rethrow_user_error(const Controller& c) {
  if (const auto* py_law = dynamic_cast<const PyController*>(&c)) py_law->rethrow();
}

ControlOutput compute(const Controller& c, const py::handle& q, const py::handle& dq) {
  const VecQ qv = vec_q(q, "q"), dqv = vec_q(dq, "dq");
  ControlOutput out;
  Status s;
  {
    py::gil_scoped_release release;  // a Python law takes it back
    s = c.compute(qv, dqv, out);
  }
  rethrow_user_error(c);
  if (s != Status::kOk) throw py::value_error(std::string(c.name()) + ": control failed: " + to_string(s));
  return out;
}

/// The laws with gains Kp, Kd on the output error.
template <class Law>
void bind_output_gain_law(py::module_& m, const char* name, const char* doc) {
  py::class_<Law, Controller>(m, name, doc)
      .def(py::init([](const Model& model, const Gait& gait, py::handle Kp, py::handle Kd) {
             return new Law(model, gait, gain(Kp, "Kp"), gain(Kd, "Kd"));
           }), "model"_a, "gait"_a, "Kp"_a, "Kd"_a, "Kp, Kd: scalars (times I) or 4 x 4 SPD matrices")
      .def_property_readonly("Kp", &Law::Kp, "proportional gain Kp (4, 4), SPD")
      .def_property_readonly("Kd", &Law::Kd, "derivative gain Kd (4, 4), SPD");
}

/// A Simulator that refuses to be used by two threads at once: advance_to and run release the
/// GIL, so without this a second thread could read or reset it mid-integration.
struct GuardedSimulator : Simulator {
  using Simulator::Simulator;
  mutable std::atomic<bool> busy{false};
};

/// Holds a GuardedSimulator for one call; throws RuntimeError if another thread holds it.
struct Busy : ThreadGuard {
  explicit Busy(const GuardedSimulator& s) : ThreadGuard(s.busy, "Simulator") {}
};

/// A read-only property of the simulator, guarded, returned by value.
template <class R>
auto getter(R (Simulator::*f)() const noexcept) {
  return [f](const GuardedSimulator& s) -> std::decay_t<R> {
    const Busy busy(s);
    return (s.*f)();
  };
}

/// advance_to in pieces of 50 control periods (stopping at a control instant changes nothing,
/// tests/cpp/test_simulator.cpp), with the GIL released for each and Ctrl-C checked between.
Outcome advance(GuardedSimulator& s, double t) {
  const Busy busy(s);
  const SimulationOptions& o = s.options();
  const double piece = 50 * (o.control_period > 0 ? o.control_period : o.output_period);
  Outcome out = s.outcome();
  while (out == Outcome::kRunning && s.time() < t) {
    const double k = std::floor(s.time() / piece + 1e-9) + 1;  // the next multiple of the piece
    const double target = std::min(t, k * piece);
    {
      py::gil_scoped_release release;
      out = s.advance_to(target);
    }
    rethrow_user_error(s.controller());
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  }
  return out;
}

template <class Vec>
py::array_t<double> rows(const std::vector<Vec>& v) {
  const py::ssize_t n = static_cast<py::ssize_t>(v.size()), m = Vec::RowsAtCompileTime;
  py::array_t<double> out({n, m});
  auto r = out.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i)
    for (py::ssize_t k = 0; k < m; ++k) r(i, k) = v[i][k];
  return out;
}


}  // namespace

void bind_control(py::module_& m) {
  py::class_<ControlOutput>(m, "ControlOutput", "One control step: the torques and the diagnostics that go with them.")
      .def_readonly("u", &ControlOutput::u, "joint torques (N m)")
      .def_readonly("y", &ControlOutput::y, "output y = q_a - h_d(theta)")
      .def_readonly("dy", &ControlOutput::dy, "its time derivative")
      .def_readonly("lyapunov", &ControlOutput::lyapunov,
                    "H_d (IDA-PBC), V ([6]), |y|^2 (IO-lin); 0 for a law without one")
      .def_readonly("lyapunov_rate", &ControlOutput::lyapunov_rate,
                    "its time derivative predicted by the theory (nominal model, continuous control)")
      .def_readonly("q_tilde", &ControlOutput::q_tilde, "IDA-PBC: q~ = q_a - q_d (= w1)")
      .def_readonly("p_tilde", &ControlOutput::p_tilde, "IDA-PBC: p~ = p_a - T_aa^-1 dq_d")
      .def_readonly("w2", &ControlOutput::w2, "IDA-PBC: w2 = T_aa^-1 R1 q~ + p~")
      .def_readonly("v_c", &ControlOutput::v_c, "IDA-PBC: v_c of v = v_c + v_t, eq. (18)")
      .def_readonly("v_t", &ControlOutput::v_t, "IDA-PBC: v_t, eq. (21)")
      .def("__repr__", [](const ControlOutput& o) {
        return "ControlOutput(u=" + py::repr(py::cast(o.u)).cast<std::string>() +
               ", lyapunov=" + std::to_string(o.lyapunov) + ")";
      }, "ControlOutput(u=..., lyapunov=...)");

  py::class_<Controller, PyController>(
      m, "Controller",
      "Base of the walking controllers. Subclass it in Python to write a law: call\n"
      "super().__init__(model, gait, name) and define torque(self, q, dq) -> u (and optionally\n"
      "lyapunov(self, q, dq) -> float); bp.simulate and the studies run it like the built-in laws.")
      .def(py::init_alias<const Model&, const Gait&, std::string>(), "model"_a, "gait"_a, "name"_a = "custom",
           "A Python law for the robot `model` (the controller's own copy) walking `gait`.")
      .def("torque", [](const Controller& c, py::handle q, py::handle dq) { return compute(c, q, dq).u; }, "q"_a,
           "dq"_a, "Joint torques u (4) at (q, dq).")
      .def("compute", &compute, "q"_a, "dq"_a,
           "The torques and the diagnostics (output, Lyapunov value, IDA-PBC terms) at (q, dq).")
      .def_property_readonly("name", &Controller::name, "the law's name in the registry (or the one given)")
      .def_property_readonly("model", &Controller::model, "the controller's own model")
      .def_property_readonly("gait", &Controller::gait, "the gait it tracks");

  py::class_<IdaPbc, Controller>(m, "IdaPbc", "The paper's IDA-PBC tracking controller v = v_c + v_t.")
      .def(py::init([](const Model& model, const Gait& gait, py::handle R1, py::handle R2) {
             return new IdaPbc(model, gait, gain(R1, "R1"), gain(R2, "R2"));
           }), "model"_a, "gait"_a, "R1"_a, "R2"_a, "R1, R2: scalars (times I) or 4 x 4 SPD matrices")
      .def_property_readonly("R1", &IdaPbc::R1, "gain R1 (4, 4), SPD")
      .def_property_readonly("R2", &IdaPbc::R2, "gain R2 (4, 4), SPD");

  bind_output_gain_law<PassivityHzd>(m, "PassivityHzd", "The passivity-based HZD controller of [6], eq. (6).");
  bind_output_gain_law<IoLinearization>(m, "IoLinearization", "HZD input-output linearization with PD.");
  bind_output_gain_law<OutputPd>(m, "OutputPd", "A model-free PD on the virtual constraints (a baseline).");

  // ---- the setup layer (setup.hpp) ----
  m.attr("DEFAULT_RATE") = kDefaultRate;
  m.attr("MAX_STEPS") = kMaxSteps;
  m.attr("MAX_DELAY_SAMPLES") = kMaxDelaySamples;
  m.attr("PBC_OMEGA") = kPbcOmega;
  const VecU q_offset = Eigen::Map<const VecU>(kCaseStudyQOffset);
  m.attr("CASE_STUDY_Q_OFFSET") = py::make_tuple(q_offset[0], q_offset[1], q_offset[2], q_offset[3]);
  m.attr("CASE_STUDY_VELOCITY_SCALE") = kCaseStudyVelocityScale;
  m.def("pbc_gains", [](const Gait& gait, double omega) {
        const PdGains g = pbc_gains(gait, omega);
        return py::make_tuple(g.Kp, g.Kd);
      }, "gait"_a, "omega"_a = kPbcOmega,
      "(Kp, Kd) = (omega^2 Mbar*, 2 omega Mbar*) of the [6] controller, Mbar* at the gait's mid-step.");
  m.def("controller_registry", [] {
        py::list out;
        for (const ControllerSpec& s : controller_registry()) {
          py::dict d;
          d["name"] = s.name;
          d["summary"] = s.summary;
          d["gains"] = s.gains;
          d["rate"] = s.rate_doc;
          out.append(d);
        }
        return out;
      }, "The built-in laws in their fixed order: dicts with name, summary, gains (names) and rate "
         "(what the tuning rate sets).");
  m.def("controller_gains", [](const std::string& name, const Gait& gait, double rate) {
        return gains_to_dict(controller_gains(name, gait, rate));
      }, "name"_a, "gait"_a, "rate"_a = kDefaultRate,
      "The gains of law `name` at tuning rate `rate` (1/s; DEFAULT_RATE gives its defaults).");
  m.def("make_controller", [](const std::string& name, const Model& model, const Gait& gait, const py::dict& gains) {
        return make_controller(name, model, gait, gains_from(gains));
      }, "name"_a, "model"_a, "gait"_a, "gains"_a = py::dict(),
      "Law `name` with its default gains, each overridden by an entry of `gains` (scalar or matrix).");
  m.def("orbit_state", [](const Model& model, const Gait& gait, py::object theta) {
        const State x = orbit_state(model, gait, theta.is_none() ? gait.theta_plus : theta.cast<double>());
        return py::make_tuple(x.q, x.dq);
      }, "model"_a, "gait"_a, "theta"_a = py::none(),
      "(q, dq) on the gait's periodic orbit at theta (default theta+, right after an impact).");
  m.def("off_orbit_state", [](const Model& model, const Gait& gait, py::handle q_offset, double velocity_scale) {
        const State x = off_orbit_state(model, gait, py_convert::vec_u(q_offset, "q_offset"), velocity_scale);
        return py::make_tuple(x.q, x.dq);
      }, "model"_a, "gait"_a, "q_offset"_a = q_offset, "velocity_scale"_a = kCaseStudyVelocityScale,
      "The documented off-orbit start of the case studies: the orbit state at theta+ with the "
      "joints offset by q_offset (rad) and the velocity scaled.");

  py::enum_<Outcome>(m, "Outcome", "How a simulation run ended (or that it has not yet).")
      .value("running", Outcome::kRunning, "not decided yet")
      .value("completed", Outcome::kCompleted, "options.steps impacts")
      .value("fell", Outcome::kFell,
             "a fall: a link below the ground, a foot strike behind, pull or slip, too long a step, walking backward")
      .value("invalid_impact", Outcome::kInvalidImpact, "an impact with a singular map, a negative impulse or no lift-off")
      .value("solver_failure", Outcome::kSolverFailure, "CVODE, the plant dynamics or the controller failed");

  // ---- real-robot conditions (hardware.hpp) ----
  py::enum_<VelocitySource>(m, "VelocitySource", "The joint velocity the controller is given.")
      .value("exact", VelocitySource::kExact, "the true dq")
      .value("difference", VelocitySource::kDifference, "backward difference of the readings")
      .value("filtered", VelocitySource::kFiltered, "that difference through a first-order low-pass");

  py::class_<ActuatorOptions>(m, "ActuatorOptions", "The motors: torque limit, rate limit, first-order lag (0 = off).")
      .def(py::init<>(), "All off: ideal motors.")
      .def_readwrite("torque_limit", &ActuatorOptions::torque_limit, "N m on every joint (RABBIT: 150); 0 = none")
      .def_readwrite("rate_limit", &ActuatorOptions::rate_limit, "N m/s on every joint; 0 = none")
      .def_readwrite("time_constant", &ActuatorOptions::time_constant, "s, first-order motor lag; 0 = none")
      .def("any", &ActuatorOptions::any, "whether some switch is on")
      .def("validate", &ActuatorOptions::validate, "Raise bipedpbc.Error naming the bad option.");

  py::class_<SensingOptions>(m, "SensingOptions", "The sensors: encoders, noise, delay, velocity estimate (0 = off).")
      .def(py::init<>(), "All off: exact q and dq, no delay.")
      .def_readwrite("encoder_resolution", &SensingOptions::encoder_resolution,
                     "rad per count on every angle; 0 = exact (14 bits: 2 pi / 16384)")
      .def_readwrite("noise_std", &SensingOptions::noise_std, "rad, Gaussian noise on every angle; 0 = none")
      .def_readwrite("noise_seed", &SensingOptions::noise_seed, "seed of the noise draws")
      .def_readwrite("delay_samples", &SensingOptions::delay_samples,
                     "the controller sees the readings of this many control instants ago (0 to 16)")
      .def_property("velocity", [](const SensingOptions& o) { return std::string(to_string(o.velocity)); },
                    [](SensingOptions& o, const std::string& v) { o.velocity = velocity_source_from_string(v); },
                    "'exact', 'difference' or 'filtered'")
      .def_readwrite("velocity_cutoff", &SensingOptions::velocity_cutoff,
                     "rad/s, corner of the filtered difference (default 2 pi 100 Hz)")
      .def("any", &SensingOptions::any, "whether some switch is on")
      .def("validate", &SensingOptions::validate, "Raise bipedpbc.Error naming the bad option.");

  py::class_<Sensor::Reading>(m, "SensorReading", "What reaches the controller: q, dq and the labelling they were read in.")
      .def_readonly("q", &Sensor::Reading::q, "configuration (5,), rad")
      .def_readonly("dq", &Sensor::Reading::dq, "velocity (5,), rad/s")
      .def_readonly("impacts", &Sensor::Reading::impacts, "impacts before it was read");

  py::class_<Sensor>(m, "Sensor", "The controller's view of the robot at the control instants (hardware.hpp).")
      .def(py::init<const SensingOptions&, double>(), "options"_a, "period"_a, "Sensors sampled every `period` s.")
      .def("reset", [](Sensor& s, py::handle q0, py::handle dq0) { return s.reset(vec_q(q0, "q0"), vec_q(dq0, "dq0")); },
           "q0"_a, "dq0"_a, "Starts at (q0, dq0); returns what the controller sees (a Reading).")
      .def("sample", [](Sensor& s, py::handle q, py::handle dq) { return s.sample(vec_q(q, "q"), vec_q(dq, "dq")); },
           "q"_a, "dq"_a, "A control instant one period after the last: what reaches the controller.")
      .def("impact", [](Sensor& s, py::handle q, py::handle dq) { return s.impact(vec_q(q, "q"), vec_q(dq, "dq_predicted")); },
           "q"_a, "dq_predicted"_a,
           "At an impact, with the relabelled true q and the predicted post-impact velocity estimate.")
      .def_property_readonly("last_reading", &Sensor::last_reading, "the estimator's last reading (5,), rad")
      .def_property_readonly("velocity", &Sensor::velocity, "the estimator's velocity (5,), rad/s")
      .def_property_readonly("impacts", &Sensor::impacts, "impacts so far")
      .def_property_readonly("options", &Sensor::options);

  py::class_<Actuator>(m, "Actuator", "The motors between the controller's command and the joints (hardware.hpp).")
      .def(py::init<const ActuatorOptions&>(), "options"_a)
      .def("reset", [](Actuator& a, double t, py::handle u) { a.reset(t, py_convert::vec_u(u, "u")); }, "t"_a, "u"_a,
           "Starts at time t with the motors delivering the command u (saturated).")
      .def("command", [](Actuator& a, double t, py::handle u) { a.command(t, py_convert::vec_u(u, "u")); }, "t"_a,
           "u"_a, "A new command at the control instant t.")
      .def("torque", &Actuator::torque, "t"_a, "The joint torques (4,) at time t, N m.")
      .def_property_readonly("saturated", &Actuator::saturated, "some joint's target is at the torque limit")
      .def("impact", &Actuator::impact, "Relabels the motors' state after an impact.")
      .def_property_readonly("options", &Actuator::options);

  py::class_<RunStats>(m, "RunStats", "What a run asked of the robot, over its control instants.")
      .def_readonly("peak_torque", &RunStats::peak_torque, "max |u_i| applied, N m")
      .def_readonly("peak_friction_ratio", &RunStats::peak_friction_ratio, "max |F_t|/F_n of the stance foot")
      .def_readonly("samples", &RunStats::samples, "control instants")
      .def_readonly("saturated_samples", &RunStats::saturated_samples, "instants with a joint at the torque limit")
      .def_property_readonly("saturated_fraction", &RunStats::saturated_fraction, "saturated_samples / samples");

  py::class_<SimulationOptions>(m, "SimulationOptions", "Settings of a Simulator run: control hold, tolerances, fall checks.")
      .def(py::init<>(), "The defaults (1 ms hold, 20 steps, rtol = atol = 1e-8).")
      .def_readwrite("control_period", &SimulationOptions::control_period,
                     "s; the controller's torque is held for this long (0 = continuous control)")
      .def_readwrite("output_period", &SimulationOptions::output_period,
                     "s; sampling of the record under continuous control")
      .def_readwrite("steps", &SimulationOptions::steps, "stop after this many impacts")
      .def_readwrite("rtol", &SimulationOptions::rtol, "CVODE relative tolerance")
      .def_readwrite("atol", &SimulationOptions::atol, "CVODE absolute tolerance")
      .def_readwrite("max_step_factor", &SimulationOptions::max_step_factor,
                     "a step longer than this times the gait period is a fall")
      .def_readwrite("backward_margin", &SimulationOptions::backward_margin,
                     "rad; theta below theta+ - margin is walking backward (a fall)")
      .def_readwrite("unilateral_contact", &SimulationOptions::unilateral_contact,
                     "a stance foot that would need to pull on the ground is a fall")
      .def_readwrite("enforce_friction", &SimulationOptions::enforce_friction,
                     "friction beyond mu at the stance foot or impact ends the run")
      .def_readwrite("friction", &SimulationOptions::friction, "friction coefficient mu")
      .def_readwrite("record", &SimulationOptions::record, "keep the trajectory samples")
      .def_readwrite("record_every", &SimulationOptions::record_every,
                     "keep every k-th sample (the start, the impacts and a fall always)")
      .def_readwrite("restart_at_samples", &SimulationOptions::restart_at_samples,
                     "True: restart CVODE at every control instant; False (default): keep its history "
                     "and absorb the torque jump in a state offset (docs/simulation.md).")
      .def_readwrite("actuators", &SimulationOptions::actuators, "the motors (ActuatorOptions; all off by default)")
      .def_readwrite("sensing", &SimulationOptions::sensing, "the sensors (SensingOptions; all off by default)")
      .def("validate", &SimulationOptions::validate, "Raise bipedpbc.Error naming the bad option.");

  py::class_<StepRecord>(m, "StepRecord", "One completed step of a simulation: its timing, length and impact.")
      .def_readonly("index", &StepRecord::index, "step number, 0 for the first")
      .def_readonly("t_start", &StepRecord::t_start, "time the step started, s")
      .def_readonly("t_impact", &StepRecord::t_impact, "time of the impact that ended it, s")
      .def_readonly("period", &StepRecord::period, "t_impact - t_start, s")
      .def_readonly("length", &StepRecord::length, "swing-foot x at the impact (relative to the stance foot), m")
      .def_readonly("lyapunov_before", &StepRecord::lyapunov_before, "controller Lyapunov value right before the impact")
      .def_readonly("lyapunov_after", &StepRecord::lyapunov_after, "... right after the impact and relabelling")
      .def_readonly("impulse", &StepRecord::impulse, "(tangential, normal) ground impulse, N s")
      .def_readonly("liftoff_velocity", &StepRecord::liftoff_velocity,
                    "velocity (x, z) of the old stance foot right after the impact, m/s")
      .def_readonly("q_minus", &StepRecord::q_minus, "configuration right before the impact (5,), rad")
      .def_readonly("dq_minus", &StepRecord::dq_minus, "velocity right before the impact (5,), rad/s")
      .def_readonly("q_plus", &StepRecord::q_plus, "configuration right after the impact, relabelled (5,), rad")
      .def_readonly("dq_plus", &StepRecord::dq_plus, "velocity right after the impact, relabelled (5,), rad/s");

  py::class_<GuardedSimulator>(m, "Simulator",
                               "Hybrid closed-loop simulation on CVODE (the controller must outlive it). One thread "
                               "at a time: a call while another thread runs it raises RuntimeError.")
      .def(py::init<const Model&, const Controller&, const SimulationOptions&>(), "plant"_a, "controller"_a,
           py::arg_v("options", SimulationOptions{}, "SimulationOptions()"), py::keep_alive<1, 3>(),
           "A closed loop of `plant` (the true robot) and `controller` (with its own model).")
      .def("reset", [](GuardedSimulator& s, py::handle q0, py::handle dq0) {
             const Busy busy(s);
             s.reset(vec_q(q0, "q0"), vec_q(dq0, "dq0"));
             rethrow_user_error(s.controller());
           }, "q0"_a, "dq0"_a, "Starts at (q0, dq0) at t = 0, stance foot at world x = 0.")
      .def("advance_to", [](GuardedSimulator& s, double t) {
             if (!std::isfinite(t))
               throw py::value_error("advance_to: t must be a finite time in s (run() goes to the end), got " +
                                     std::to_string(t));
             return advance(s, t);
           }, "t"_a,
           "Integrates until time t or until the run ends; returns the outcome so far. Ctrl-C stops it at a "
           "control instant (KeyboardInterrupt; the state so far stays readable).")
      .def("run", [](GuardedSimulator& s) { return advance(s, std::numeric_limits<double>::infinity()); },
           "Runs until the outcome is decided: options.steps impacts, a fall or a failure.")
      .def("set_disturbance", [](GuardedSimulator& s, py::handle tau) {
             const Busy busy(s);
             s.set_disturbance(py_convert::vec_u(tau, "tau"));
           }, "tau"_a, "Extra joint torques (4) added to the controller's, held until changed.")
      .def_property_readonly("outcome", getter(&Simulator::outcome), "the Outcome so far (running until decided)")
      .def_property_readonly("reason", getter(&Simulator::reason), "why the run ended, in words")
      .def_property_readonly("solver_flag", getter(&Simulator::solver_flag), "CVODE's flag when it failed, else 0")
      .def_property_readonly("time", getter(&Simulator::time), "simulation time t, s")
      .def_property_readonly("q", getter(&Simulator::q), "configuration now (5,), rad, in the current step's labelling")
      .def_property_readonly("dq", getter(&Simulator::dq), "velocity now (5,), rad/s")
      .def_property_readonly("u", getter(&Simulator::u), "the torque held now")
      .def_property_readonly("control", getter(&Simulator::control), "the controller's output at the last control instant")
      .def_property_readonly("stats", getter(&Simulator::stats), "peak torque and friction, saturation (RunStats)")
      .def_property_readonly("stance_foot_x", getter(&Simulator::stance_foot_x), "world x of the stance foot, m")
      .def_property_readonly("steps_completed", getter(&Simulator::steps_completed), "number of impacts so far")
      .def_property_readonly("steps", getter(&Simulator::steps), "a StepRecord for every completed step")
      .def_property_readonly("solver_steps", getter(&Simulator::solver_steps), "CVODE steps taken")
      .def_property_readonly("rhs_evaluations", getter(&Simulator::rhs_evaluations), "CVODE right-hand-side evaluations")
      .def_property_readonly("solver_restarts", getter(&Simulator::solver_restarts),
                             "CVODE restarts: the start, impacts, disturbance changes, and samples that needed one")
      .def_property_readonly("samples_on_root_terms", getter(&Simulator::samples_on_root_terms),
                             "control instants of this run whose model terms came from the root function at the same state")
      .def("trajectory", [](const GuardedSimulator& s) {
             const Busy busy(s);
             const Trajectory& tr = s.trajectory();
             py::dict d;
             d["t"] = py::array_t<double>(static_cast<py::ssize_t>(tr.t.size()), tr.t.data());
             d["q"] = rows(tr.q);
             d["dq"] = rows(tr.dq);
             d["u"] = rows(tr.u);
             d["step"] = py::array_t<int>(static_cast<py::ssize_t>(tr.step.size()), tr.step.data());
             d["lyapunov"] = py::array_t<double>(static_cast<py::ssize_t>(tr.lyapunov.size()), tr.lyapunov.data());
             d["hip_x"] = py::array_t<double>(static_cast<py::ssize_t>(tr.hip_x.size()), tr.hip_x.data());
             return d;
           }, "The recorded samples as numpy arrays: t, q, dq, u, step, lyapunov, hip_x (copies).")
      .def("take_trajectory", [](GuardedSimulator& s) {
             const Busy busy(s);
             return owned_trajectory(s.take_trajectory());
           }, "The samples recorded so far as numpy arrays that own the simulator's buffers (no copy); "
              "the simulator's record starts again empty.");
}

}  // namespace bipedpbc::bindings
