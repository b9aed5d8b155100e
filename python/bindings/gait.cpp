// Bindings of the virtual constraints (Bezier, Gait) and the hybrid zero dynamics.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>

#include "bipedpbc/zero_dynamics.hpp"
#include "convert.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace bipedpbc::bindings {
namespace {

double finite(py::handle v, const char* name) { return py_convert::scalar(v, name); }

}  // namespace

void bind_gait(py::module_& m) {
  m.def("bezier", [](py::handle alpha, double s) {
        const BezierValue b = bezier<kDof>(BezierCoefficients(py_convert::matrix(alpha, "alpha", 4, 7)), s);
        return py::make_tuple(b.value, b.d1, b.d2);
      }, "alpha"_a, "s"_a, "Degree-6 Bezier polynomials and their first two s-derivatives at s.");

  py::class_<Gait>(m, "Gait", "Virtual constraints q_a = h_d(theta): degree-6 Bezier polynomials in the phase.")
      .def(py::init<>(), "An empty gait (alpha = 0, theta+ = theta- = 0, RABBIT's parameters); set its fields or load one.")
      // Gait.default is defined in bipedpbc/__init__.py (it finds the packaged data file); this
      // declaration gives it a signature in the generated stub and forwards to that definition.
      .def_static("default", [](std::optional<std::string> robot) {
             return py::module_::import("bipedpbc").attr("_default_gait")(robot);
           }, "robot"_a = py::none(),
           "The shipped gait of a shipped robot (bipedpbc.robots()): a Gait for RABBIT (no argument: its "
           "optimized T = 0.5 s, S = 0.4 m gait, docs/gait.md), a RobotGait for the others.")
      .def_property("alpha", [](const Gait& g) { return Eigen::MatrixXd(g.alpha); },
                    [](Gait& g, py::handle a) { g.alpha = py_convert::matrix(a, "alpha", 4, 7); },
                    "Bezier coefficients (4, 7): rows q1..q4, columns alpha_0..alpha_6")
      .def_property("theta_plus", [](const Gait& g) { return g.theta_plus; },
                    [](Gait& g, py::handle v) { g.theta_plus = finite(v, "theta_plus"); },
                    "theta right after an impact (start of the step), rad")
      .def_property("theta_minus", [](const Gait& g) { return g.theta_minus; },
                    [](Gait& g, py::handle v) { g.theta_minus = finite(v, "theta_minus"); },
                    "theta right before an impact (end of the step), rad, > theta_plus")
      .def_readwrite("period", &Gait::period, "design step period T on the orbit, s")
      .def_readwrite("step_length", &Gait::step_length, "design step length S, m")
      .def_readwrite("description", &Gait::description, "free text describing the gait")
      .def_readwrite("parameters", &Gait::parameters, "the robot the gait was designed for")
      .def_readwrite("design_json", &Gait::design_json,
                     "free-form design record (optimizer, constraint margins), JSON text")
      .def("validate", &Gait::validate,
           "Raise bipedpbc.Error naming an inconsistency (theta- <= theta+, alpha_0 not relabelled alpha_6, ...).")
      .def("check_against", &Gait::check_against, "model"_a, "tol"_a = 1e-6,
           "Raise bipedpbc.Error unless the gait fits `model` (foot on the ground at theta-, theta+ consistent) to `tol`.")
      .def("phase", &Gait::phase, "theta"_a,
           "s = (theta - theta+) / (theta- - theta+): 0 at the start of the step, 1 at its end.")
      .def("desired", [](const Gait& g, double theta) {
             VecU hd, dhd, ddhd;
             g.desired(theta, hd, dhd, ddhd);
             return py::make_tuple(hd, dhd, ddhd);
           }, "theta"_a, "(h_d, dh_d/dtheta, d2h_d/dtheta2) at theta")
      .def("configuration", [](const Gait& g, double theta, std::optional<const Model*> model) {
             return manifold_point(model ? **model : Model(g.parameters), g, theta).q;
           }, "theta"_a, "model"_a = py::none(),
           "The configuration q on the zero-dynamics manifold at theta (for the gait's own robot unless a model is given).")
      .def("manifold_point", [](const Gait& g, double theta, std::optional<const Model*> model) {
             const ManifoldPoint p = manifold_point(model ? **model : Model(g.parameters), g, theta);
             return py::make_tuple(p.q, p.dq, p.ddq);
           }, "theta"_a, "model"_a = py::none(), "(q, dq/dtheta, d2q/dtheta2) on the manifold")
      .def_static("load", [](const py::object& path) { return Gait::load(py_convert::path(path)); }, "path"_a,
                  "Read a gait file (JSON, docs/files.md).")
      .def_static("from_json", [](py::handle t) { return Gait::from_json(py_convert::text(t, "gait text")); }, "text"_a, "Parse the JSON text of a gait file (docs/files.md).")
      .def("to_json", &Gait::to_json, "The gait as the JSON text of a gait file.")
      .def("save", [](const Gait& g, const py::object& path) { g.save(py_convert::path(path)); }, "path"_a,
           "Write a gait file (JSON, docs/files.md).")
      .def_static("from_free_coefficients", [](const Model& model, py::handle free) {
             return make_invariant_gait(model, py_convert::matrix(free, "free", 4, 5));
           }, "model"_a, "free"_a,
           "The hybrid-invariant gait with alpha_2..alpha_6 = free (4, 5); alpha_0, alpha_1, theta+- follow.");

  py::class_<HzdAnalysis>(m, "HzdAnalysis", "Hybrid zero dynamics: fixed point and stability of the gait.")
      .def_readonly("periodic", &HzdAnalysis::periodic, "a fixed point exists with theta increasing over the whole step")
      .def_readonly("delta2", &HzdAnalysis::delta2,
                    "(sigma+/sigma-)^2: derivative of the restricted Poincare map (stable in (0, 1))")
      .def_readonly("zeta_minus", &HzdAnalysis::zeta_minus, "fixed point: sigma^2/2 right before the impact")
      .def_readonly("zeta_plus", &HzdAnalysis::zeta_plus, "sigma^2/2 right after the impact")
      .def_readonly("w_minus", &HzdAnalysis::w_minus, "W(theta-) = integral of I G_5 over the step")
      .def_readonly("zeta_margin", &HzdAnalysis::zeta_margin, "min over the step of zeta(theta) on the orbit (> 0 for walking)")
      .def_readonly("inertia_min", &HzdAnalysis::inertia_min,
                    "min over the step of I(theta) = sigma/dtheta (> 0: theta moves with sigma)")
      .def_readonly("period", &HzdAnalysis::period, "step period T on the orbit, s (0 if not periodic)")
      .def_readonly("step_length", &HzdAnalysis::step_length, "step length S, m")
      .def_readonly("invariance_error", &HzdAnalysis::invariance_error,
                    "|h_d'(theta+) - dq_a+/dtheta+|: 0 for a hybrid-invariant gait")
      .def_readonly("impact", &HzdAnalysis::impact, "the impact on the orbit (impulse, lift-off velocity)")
      .def_readonly("q_minus", &HzdAnalysis::q_minus, "pre-impact configuration on the orbit (5,), rad")
      .def_readonly("dq_minus", &HzdAnalysis::dq_minus, "pre-impact velocity on the orbit (5,), rad/s");

  py::class_<ZeroDynamics>(m, "ZeroDynamics", "Hybrid zero dynamics of a gait on a model.")
      .def(py::init<const Model&, const Gait&, int>(), "model"_a, "gait"_a, "panels"_a = 64,
           "Analyses `gait` on `model` with `panels` Gauss-Legendre panels (8 nodes each) over the step.")
      .def_property_readonly("analysis", &ZeroDynamics::analysis, "the HzdAnalysis: fixed point, stability, period")
      .def("poincare_map", &ZeroDynamics::poincare_map, "zeta_minus"_a,
           "zeta- of the next step from zeta- of this one; NaN if theta stops before theta-.")
      .def("zeta", &ZeroDynamics::zeta, "theta"_a, "zeta_plus"_a, "zeta(theta) = zeta+ - W(theta) for a step that starts with zeta_plus.")
      .def("inertia", &ZeroDynamics::inertia, "theta"_a, "I(theta) = sigma / dtheta on the manifold, kg m^2.")
      .def("acceleration", &ZeroDynamics::acceleration, "theta"_a, "dtheta"_a,
           "d2 theta/dt2 on the manifold at (theta, dtheta), rad/s^2.")
      .def("sample", [](const ZeroDynamics& z, int n) { return samples_to_dict(z.sample(n)); }, "n"_a,
           "n samples of the orbit uniform in theta: dict of arrays t, theta, dtheta, ddtheta, zeta, q, dq, ddq, u, stance_force, swing_foot")
      .def("sample_at_thetas", [](const ZeroDynamics& z, const std::vector<double>& thetas) {
             std::vector<GaitSample> s;
             for (double th : thetas) s.push_back(z.sample_at(th));
             return samples_to_dict(s);
           }, "thetas"_a, "samples at given theta values (time not filled)");
}

}  // namespace bipedpbc::bindings
