// Bindings of the controllers and the hybrid simulator.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bipedpbc/simulator.hpp"
#include "bipedpbc/tuning.hpp"
#include "convert.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace bipedpbc::bindings {
namespace {

using py_convert::vec5;

/// A gain given as a scalar k (meaning k I) or a 4 x 4 matrix. Values are validated by the
/// controller (bipedpbc.Error naming the gain), shapes here.
Mat4 gain(const py::handle& obj, const char* name) {
  if (py::isinstance<py::float_>(obj) || py::isinstance<py::int_>(obj)) return obj.cast<double>() * Mat4::Identity();
  return py_convert::matrix(obj, name, 4, 4, false);
}

Vec4 torque(Controller& c, const py::handle& q, const py::handle& dq) {
  Vec4 u;
  const Status s = c.compute(vec5(q, "q"), vec5(dq, "dq"), u);
  if (s != Status::kOk) throw py::value_error(std::string(c.name()) + ": control failed: " + to_string(s));
  return u;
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
  py::class_<Controller>(m, "Controller", "Base of the walking controllers.")
      .def("torque", &torque, "q"_a, "dq"_a, "Joint torques u (4) at (q, dq).")
      .def_property_readonly("name", &Controller::name)
      .def_property_readonly("lyapunov", &Controller::lyapunov, "Lyapunov value at the last torque() call")
      .def_property_readonly("lyapunov_rate", &Controller::lyapunov_rate,
                             "its time derivative predicted by the theory (nominal model, continuous control)")
      .def_property_readonly("output", &Controller::output, "y = q_a - h_d(theta)")
      .def_property_readonly("output_rate", &Controller::output_rate)
      .def_property_readonly("model", &Controller::model)
      .def_property_readonly("gait", &Controller::gait);

  py::class_<IdaPbc, Controller>(m, "IdaPbc", "The paper's IDA-PBC tracking controller v = v_c + v_t.")
      .def(py::init([](const Model& model, const Gait& gait, py::handle R1, py::handle R2) {
             return new IdaPbc(model, gait, gain(R1, "R1"), gain(R2, "R2"));
           }), "model"_a, "gait"_a, "R1"_a = 200.0, "R2"_a = 200.0)
      .def_property_readonly("R1", &IdaPbc::R1)
      .def_property_readonly("R2", &IdaPbc::R2)
      .def_property_readonly("q_tilde", &IdaPbc::q_tilde)
      .def_property_readonly("p_tilde", &IdaPbc::p_tilde)
      .def_property_readonly("w1", &IdaPbc::w1)
      .def_property_readonly("w2", &IdaPbc::w2)
      .def_property_readonly("v_c", &IdaPbc::v_c)
      .def_property_readonly("v_t", &IdaPbc::v_t);

  py::class_<PassivityHzd, Controller>(m, "PassivityHzd", "The passivity-based HZD controller of [6], eq. (6).")
      .def(py::init([](const Model& model, const Gait& gait, py::handle Kp, py::handle Kd) {
             return new PassivityHzd(model, gait, gain(Kp, "Kp"), gain(Kd, "Kd"));
           }), "model"_a, "gait"_a, "Kp"_a, "Kd"_a)
      .def_property_readonly("Kp", &PassivityHzd::Kp)
      .def_property_readonly("Kd", &PassivityHzd::Kd);

  py::class_<IoLinearization, Controller>(m, "IoLinearization", "HZD input-output linearization with PD.")
      .def(py::init([](const Model& model, const Gait& gait, py::handle Kp, py::handle Kd) {
             return new IoLinearization(model, gait, gain(Kp, "Kp"), gain(Kd, "Kd"));
           }), "model"_a, "gait"_a, "Kp"_a, "Kd"_a)
      .def_property_readonly("Kp", &IoLinearization::Kp)
      .def_property_readonly("Kd", &IoLinearization::Kd);

  m.attr("PBC_OMEGA") = kPbcOmega;
  m.def("pbc_gains", [](const Gait& gait, double omega) {
        const PdGains g = pbc_gains(gait, omega);
        return py::make_tuple(g.Kp, g.Kd);
      }, "gait"_a, "omega"_a = kPbcOmega,
      "(Kp, Kd) = (omega^2 Mbar*, 2 omega Mbar*) of the [6] controller, Mbar* at the gait's mid-step.");

  py::enum_<Outcome>(m, "Outcome")
      .value("running", Outcome::kRunning)
      .value("completed", Outcome::kCompleted)
      .value("fell", Outcome::kFell)
      .value("invalid_impact", Outcome::kInvalidImpact)
      .value("solver_failure", Outcome::kSolverFailure);

  py::class_<SimulationOptions>(m, "SimulationOptions")
      .def(py::init<>())
      .def_readwrite("control_period", &SimulationOptions::control_period)
      .def_readwrite("output_period", &SimulationOptions::output_period)
      .def_readwrite("steps", &SimulationOptions::steps)
      .def_readwrite("rtol", &SimulationOptions::rtol)
      .def_readwrite("atol", &SimulationOptions::atol)
      .def_readwrite("max_step_factor", &SimulationOptions::max_step_factor)
      .def_readwrite("backward_margin", &SimulationOptions::backward_margin)
      .def_readwrite("unilateral_contact", &SimulationOptions::unilateral_contact)
      .def_readwrite("enforce_friction", &SimulationOptions::enforce_friction)
      .def_readwrite("friction", &SimulationOptions::friction)
      .def_readwrite("record", &SimulationOptions::record)
      .def_readwrite("restart_at_samples", &SimulationOptions::restart_at_samples,
                     "True: restart CVODE at every control instant; False (default): keep its history "
                     "and absorb the torque jump in a state offset (docs/simulation.md).")
      .def("validate", &SimulationOptions::validate);

  py::class_<StepRecord>(m, "StepRecord")
      .def_readonly("index", &StepRecord::index)
      .def_readonly("t_start", &StepRecord::t_start)
      .def_readonly("t_impact", &StepRecord::t_impact)
      .def_readonly("period", &StepRecord::period)
      .def_readonly("length", &StepRecord::length)
      .def_readonly("lyapunov_before", &StepRecord::lyapunov_before)
      .def_readonly("lyapunov_after", &StepRecord::lyapunov_after)
      .def_readonly("impulse", &StepRecord::impulse)
      .def_readonly("liftoff_velocity", &StepRecord::liftoff_velocity)
      .def_readonly("q_minus", &StepRecord::q_minus)
      .def_readonly("dq_minus", &StepRecord::dq_minus)
      .def_readonly("q_plus", &StepRecord::q_plus)
      .def_readonly("dq_plus", &StepRecord::dq_plus);

  py::class_<Simulator>(m, "Simulator", "Hybrid closed-loop simulation on CVODE (the controller must outlive it).")
      .def(py::init<const Model&, Controller&, const SimulationOptions&>(), "plant"_a, "controller"_a,
           "options"_a = SimulationOptions{}, py::keep_alive<1, 3>())
      .def("reset", [](Simulator& s, py::handle q0, py::handle dq0) { s.reset(vec5(q0, "q0"), vec5(dq0, "dq0")); },
           "q0"_a, "dq0"_a)
      .def("advance_to", [](Simulator& s, double t) {
             py::gil_scoped_release release;
             return s.advance_to(t);
           }, "t"_a)
      .def("run", [](Simulator& s) {
             py::gil_scoped_release release;
             return s.run();
           })
      .def("set_disturbance", [](Simulator& s, py::handle tau) { s.set_disturbance(py_convert::vec4(tau, "tau")); }, "tau"_a)
      .def_property_readonly("outcome", &Simulator::outcome)
      .def_property_readonly("reason", &Simulator::reason)
      .def_property_readonly("solver_flag", &Simulator::solver_flag)
      .def_property_readonly("time", &Simulator::time)
      .def_property_readonly("q", &Simulator::q)
      .def_property_readonly("dq", &Simulator::dq)
      .def_property_readonly("u", &Simulator::u)
      .def_property_readonly("stance_foot_x", &Simulator::stance_foot_x)
      .def_property_readonly("steps_completed", &Simulator::steps_completed)
      .def_property_readonly("steps", &Simulator::steps)
      .def_property_readonly("solver_steps", &Simulator::solver_steps)
      .def_property_readonly("rhs_evaluations", &Simulator::rhs_evaluations)
      .def_property_readonly("solver_restarts", &Simulator::solver_restarts)
      .def("trajectory", [](const Simulator& s) {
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
           }, "The recorded samples as numpy arrays: t, q, dq, u, step, lyapunov, hip_x.");
}

}  // namespace bipedpbc::bindings
