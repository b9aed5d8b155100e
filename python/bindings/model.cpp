// Bindings of Parameters, Model and the port-Hamiltonian form.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bipedpbc/hamiltonian.hpp"
#include "bipedpbc/model.hpp"
#include "convert.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace bipedpbc::bindings {
namespace {

using py_convert::vec4;
using py_convert::vec5;

py::array_t<double> stack(const std::array<Mat5, 4>& mats) {
  py::array_t<double> out({4, 5, 5});
  auto r = out.mutable_unchecked<3>();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) r(i, j, k) = mats[i](j, k);
  return out;
}

void raise_if(Status s, const char* what) {
  if (s != Status::kOk) throw py::value_error(std::string(what) + ": " + to_string(s));
}

}  // namespace

void bind_model(py::module_& m) {
  py::enum_<Status>(m, "Status")
      .value("ok", Status::kOk)
      .value("not_positive_definite", Status::kNotPositiveDefinite)
      .value("not_finite", Status::kNotFinite)
      .value("solver_failure", Status::kSolverFailure);

  py::class_<Link>(m, "Link", "One rigid link: mass (kg), length (m), com (m from the proximal joint), inertia (kg m^2 about the CoM).")
      .def(py::init([](double mass, double length, double com, double inertia) {
             return Link{mass, length, com, inertia};
           }),
           "mass"_a, "length"_a, "com"_a, "inertia"_a)
      .def_readwrite("mass", &Link::mass)
      .def_readwrite("length", &Link::length)
      .def_readwrite("com", &Link::com)
      .def_readwrite("inertia", &Link::inertia)
      .def("__repr__", [](const Link& l) {
        return "Link(mass=" + std::to_string(l.mass) + ", length=" + std::to_string(l.length) +
               ", com=" + std::to_string(l.com) + ", inertia=" + std::to_string(l.inertia) + ")";
      });

  py::class_<Parameters>(m, "Parameters", "Physical parameters of the five-link biped (RABBIT by default).")
      .def(py::init<>())
      .def_static("rabbit", &Parameters::rabbit)
      .def_static("load", [](const py::object& path) { return Parameters::load(py::str(path)); }, "path"_a, "Read a parameter file (JSON, docs/files.md).")
      .def_static("from_json", &Parameters::from_json, "text"_a)
      .def("to_json", &Parameters::to_json)
      .def("save", [](const Parameters& p, const py::object& path) { p.save(py::str(path)); }, "path"_a)
      .def("validate", &Parameters::validate)
      .def("perturbed", [](const Parameters& p, double fraction, std::uint64_t seed, const std::string& distribution,
                           bool lengths) {
             if (distribution != "signs" && distribution != "uniform")
               throw py::value_error("distribution must be 'signs' or 'uniform', got '" + distribution + "'");
             return p.perturbed(fraction, seed, distribution == "signs" ? Uncertainty::kSigns : Uncertainty::kUniform,
                                lengths);
           }, "fraction"_a, "seed"_a, "distribution"_a = "signs", "lengths"_a = false,
           "Parameters scaled by (1 + fraction * s_i), s_i seeded (docs/uncertainty.md).")
      .def_property_readonly("total_mass", &Parameters::total_mass)
      .def_readwrite("torso", &Parameters::torso)
      .def_readwrite("femur", &Parameters::femur)
      .def_readwrite("tibia", &Parameters::tibia)
      .def_readwrite("gravity", &Parameters::gravity)
      .def_readwrite("rotor_inertia", &Parameters::rotor_inertia)
      .def_readwrite("gear_ratio", &Parameters::gear_ratio);

  py::class_<ImpactResult>(m, "ImpactResult", "Rigid impact of the swing foot, relabelled.")
      .def_readonly("q_plus", &ImpactResult::q_plus)
      .def_readonly("dq_plus", &ImpactResult::dq_plus)
      .def_readonly("impulse", &ImpactResult::impulse, "(tangential, normal) ground impulse, N s")
      .def_readonly("liftoff_velocity", &ImpactResult::liftoff_velocity,
                    "velocity (x, z) of the old stance foot right after the impact")
      .def_readonly("status", &ImpactResult::status);

  py::class_<PhForm>(m, "PhForm", "Port-Hamiltonian quantities at (q, p).")
      .def_readonly("T", &PhForm::T)
      .def_property_readonly("dT", [](const PhForm& f) { return stack(f.dT); })
      .def_readonly("S", &PhForm::S)
      .def_readonly("grad_V", &PhForm::grad_V)
      .def_property_readonly("T_aa", [](const PhForm& f) { return partition(f).T_aa; })
      .def_property_readonly("T_au", [](const PhForm& f) { return partition(f).T_au; })
      .def_property_readonly("t_uu", [](const PhForm& f) { return partition(f).t_uu; })
      .def_property_readonly("S_aa", [](const PhForm& f) { return partition(f).S_aa; })
      .def_property_readonly("S_au", [](const PhForm& f) { return partition(f).S_au; });

  py::class_<Model>(m, "Model", "Planar five-link biped in single support (stance foot at the origin).")
      .def(py::init<const Parameters&>(), "parameters"_a = Parameters::rabbit())
      .def_static("rabbit", &Model::rabbit)
      .def_property_readonly("parameters", &Model::parameters)
      .def_property_readonly("angle_map", &Model::angle_map, "A in phi = A q (absolute link angles)")
      .def("absolute_angles", [](const Model& md, py::handle q) { return md.absolute_angles(vec5(q, "q")); }, "q"_a)
      .def("points", [](const Model& md, py::handle q) {
             const Points p = md.points(vec5(q, "q"));
             py::dict d;
             d["stance_foot"] = p.stance_foot;
             d["stance_knee"] = p.stance_knee;
             d["hip"] = p.hip;
             d["torso_top"] = p.torso_top;
             d["swing_knee"] = p.swing_knee;
             d["swing_foot"] = p.swing_foot;
             return d;
           }, "q"_a, "Named points (x, z), stance foot at the origin.")
      .def("hip", [](const Model& md, py::handle q) { return md.hip(vec5(q, "q")); }, "q"_a)
      .def("swing_foot", [](const Model& md, py::handle q) { return md.swing_foot(vec5(q, "q")); }, "q"_a)
      .def("swing_foot_jacobian", [](const Model& md, py::handle q) { return md.swing_foot_jacobian(vec5(q, "q")); }, "q"_a)
      .def("swing_foot_velocity", [](const Model& md, py::handle q, py::handle dq) {
             return md.swing_foot_velocity(vec5(q, "q"), vec5(dq, "dq"));
           }, "q"_a, "dq"_a)
      .def("center_of_mass", [](const Model& md, py::handle q) { return md.center_of_mass(vec5(q, "q")); }, "q"_a)
      .def("center_of_mass_jacobian", [](const Model& md, py::handle q) {
             return md.center_of_mass_jacobian(vec5(q, "q"));
           }, "q"_a)
      .def("theta", [](const Model& md, py::handle q) { return md.theta(vec5(q, "q")); }, "q"_a)
      .def("theta_curvature", [](const Model& md, py::handle q, py::handle v) {
             return md.theta_curvature(vec5(q, "q"), vec5(v, "v"));
           }, "q"_a, "v"_a, "v' (d2 theta/dq2) v")
      .def("center_of_mass_acceleration", [](const Model& md, py::handle q, py::handle dq, py::handle ddq) {
             return md.center_of_mass_acceleration(vec5(q, "q"), vec5(dq, "dq"), vec5(ddq, "ddq"));
           }, "q"_a, "dq"_a, "ddq"_a)
      .def("stance_force", [](const Model& md, py::handle q, py::handle dq, py::handle ddq) {
             return md.stance_force(vec5(q, "q"), vec5(dq, "dq"), vec5(ddq, "ddq"));
           }, "q"_a, "dq"_a, "ddq"_a, "ground reaction (tangential, normal) on the stance foot")
      .def("theta_gradient", [](const Model& md, py::handle q) { return md.theta_gradient(vec5(q, "q")); }, "q"_a)
      .def("mass_matrix", [](const Model& md, py::handle q) { return md.mass_matrix(vec5(q, "q")); }, "q"_a)
      .def("mass_matrix_partials", [](const Model& md, py::handle q) {
             std::array<Mat5, 4> dM;
             md.mass_matrix_partials(vec5(q, "q"), dM);
             return stack(dM);
           }, "q"_a, "dM/dq_i for i = 1..4, shape (4, 5, 5)")
      .def("coriolis_matrix", [](const Model& md, py::handle q, py::handle dq) {
             return md.coriolis_matrix(vec5(q, "q"), vec5(dq, "dq"));
           }, "q"_a, "dq"_a)
      .def("coriolis_vector", [](const Model& md, py::handle q, py::handle dq) {
             return md.coriolis_vector(vec5(q, "q"), vec5(dq, "dq"));
           }, "q"_a, "dq"_a)
      .def("gravity_vector", [](const Model& md, py::handle q) { return md.gravity_vector(vec5(q, "q")); }, "q"_a)
      .def("kinetic_energy", [](const Model& md, py::handle q, py::handle dq) {
             return md.kinetic_energy(vec5(q, "q"), vec5(dq, "dq"));
           }, "q"_a, "dq"_a)
      .def("potential_energy", [](const Model& md, py::handle q) { return md.potential_energy(vec5(q, "q")); }, "q"_a)
      .def("energy", [](const Model& md, py::handle q, py::handle dq) {
             return md.energy(vec5(q, "q"), vec5(dq, "dq"));
           }, "q"_a, "dq"_a)
      .def("angular_momentum", [](const Model& md, py::handle q, py::handle dq) {
             return md.angular_momentum(vec5(q, "q"), vec5(dq, "dq"));
           }, "q"_a, "dq"_a, "about the stance foot, positive toward +x")
      .def("forward_dynamics", [](const Model& md, py::handle q, py::handle dq, py::handle u) {
             Vec5 ddq;
             raise_if(md.forward_dynamics(vec5(q, "q"), vec5(dq, "dq"), vec4(u, "u"), ddq), "forward_dynamics");
             return ddq;
           }, "q"_a, "dq"_a, "u"_a, "ddq from M ddq + C dq + G = B u")
      .def("impact", [](const Model& md, py::handle q, py::handle dq) {
             return md.impact(vec5(q, "q"), vec5(dq, "dq"));
           }, "q"_a, "dq"_a)
      .def("impact_map", [](const Model& md, py::handle q, py::handle dq) {
             const ImpactResult r = md.impact(vec5(q, "q"), vec5(dq, "dq"));
             raise_if(r.status, "impact_map");
             return py::make_tuple(r.q_plus, r.dq_plus);
           }, "q"_a, "dq"_a, "(q_plus, dq_plus) after the impact, relabelled")
      .def_static("relabel", [](py::handle q) { return Model::relabel(vec5(q, "q")); }, "q"_a)
      // ---- port-Hamiltonian form ----
      .def("cholesky_factor", [](const Model& md, py::handle q) {
             Mat5 T;
             raise_if(cholesky_factor(md, vec5(q, "q"), T), "cholesky_factor");
             return T;
           }, "q"_a, "T(q_a), lower triangular with M^-1 = T T'")
      .def("momenta", [](const Model& md, py::handle q, py::handle dq) {
             const Vec5 p = momenta(md, vec5(q, "q"), vec5(dq, "dq"));
             if (!p.allFinite()) throw py::value_error("momenta: mass matrix not positive definite");
             return p;
           }, "q"_a, "dq"_a, "p = T^-1 dq")
      .def("ph_form", [](const Model& md, py::handle q, py::handle p) {
             const PhForm f = ph_form(md, vec5(q, "q"), vec5(p, "p"));
             raise_if(f.status, "ph_form");
             return f;
           }, "q"_a, "p"_a)
      .def("ph_dynamics", [](const Model& md, py::handle q, py::handle p, py::handle u) {
             Vec5 dq, dp;
             raise_if(ph_dynamics(md, vec5(q, "q"), vec5(p, "p"), vec4(u, "u"), dq, dp), "ph_dynamics");
             return py::make_tuple(dq, dp);
           }, "q"_a, "p"_a, "u"_a, "(dq, dp) = (T p, -T' grad V + S p + T' B u)");
}

}  // namespace bipedpbc::bindings
