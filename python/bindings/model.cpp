// Bindings of Parameters, Model and the port-Hamiltonian form.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bipedpbc/hamiltonian.hpp"
#include "bipedpbc/model.hpp"
#include "bipedpbc/robot.hpp"
#include "convert.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace bipedpbc::bindings {
namespace {

using py_convert::vec_u;
using py_convert::vec_q;

py::array_t<double> stack(const std::array<MatQ, 4>& mats) {
  py::array_t<double> out({4, 5, 5});
  auto r = out.mutable_unchecked<3>();
  for (int i = 0; i < kActuated; ++i)
    for (int j = 0; j < kDof; ++j)
      for (int k = 0; k < kDof; ++k) r(i, j, k) = mats[i](j, k);
  return out;
}

}  // namespace

py::object model_from_file(const py::object& path);  // robot.cpp
py::dict link_coms(const Model& md, const VecQ& q);   // robot.cpp

void bind_model(py::module_& m) {
  py::enum_<Status>(m, "Status", "Status of a computation that reports failure instead of throwing.")
      .value("ok", Status::kOk, "success")
      .value("not_positive_definite", Status::kNotPositiveDefinite,
             "a matrix that must be SPD was not (e.g. a corrupt mass matrix)")
      .value("not_finite", Status::kNotFinite, "an input or result contained NaN or Inf")
      .value("solver_failure", Status::kSolverFailure, "the ODE solver returned an error flag")
      .value("user_law_failed", Status::kUserLawFailed,
             "a control law written outside the library (e.g. in Python) failed")
      .value("invalid_argument", Status::kInvalidArgument,
             "set-up refused: invalid parameters, gait or gain (not symmetric)")
      .value("not_initialized", Status::kNotInitialized, "a control law used before a successful init()");

  py::class_<Link>(m, "Link", "One rigid link: mass (kg), length (m), com (m from the proximal joint), inertia (kg m^2 about the CoM).")
      .def(py::init([](double mass, double length, double com, double inertia) {
             return Link{mass, length, com, inertia};
           }),
           "mass"_a, "length"_a, "com"_a, "inertia"_a, "A link from its mass (kg), length (m), com (m) and inertia (kg m^2).")
      .def_readwrite("mass", &Link::mass, "kg, > 0")
      .def_readwrite("length", &Link::length, "m, > 0")
      .def_readwrite("com", &Link::com, "distance from the proximal joint to the centre of mass, m, in [0, length]")
      .def_readwrite("inertia", &Link::inertia, "kg m^2 about the CoM, >= 0")
      .def("__repr__", [](const Link& l) {
        return "Link(mass=" + std::to_string(l.mass) + ", length=" + std::to_string(l.length) +
               ", com=" + std::to_string(l.com) + ", inertia=" + std::to_string(l.inertia) + ")";
      }, "Link(mass=..., length=..., com=..., inertia=...)");

  py::class_<Parameters>(m, "Parameters", "Physical parameters of the five-link biped (RABBIT by default).")
      .def(py::init<>(), "RABBIT's parameters.")
      .def_static("rabbit", &Parameters::rabbit, "RABBIT's parameters (Chevallereau et al. 2003).")
      .def_static("load", [](const py::object& path) { return Parameters::load(py_convert::path(path)); }, "path"_a, "Read a parameter file (JSON, docs/files.md).")
      .def_static("from_json", [](py::handle t) { return Parameters::from_json(py_convert::text(t, "parameter text")); }, "text"_a, "Parse the JSON text of a parameter file (docs/files.md).")
      .def("to_json", &Parameters::to_json, "The parameters as the JSON text of a parameter file.")
      .def("save", [](const Parameters& p, const py::object& path) { p.save(py_convert::path(path)); }, "path"_a,
           "Write a parameter file (JSON, docs/files.md).")
      .def("validate", &Parameters::validate, "Raise bipedpbc.Error naming the first invalid field.")
      .def("perturbed", [](const Parameters& p, double fraction, std::uint64_t seed, const std::string& distribution,
                           bool lengths) {
             return p.perturbed(fraction, seed, uncertainty_from_string(distribution),
                                lengths);
           }, "fraction"_a, "seed"_a, "distribution"_a = "signs", "lengths"_a = false,
           "Parameters scaled by (1 + fraction * s_i), s_i seeded (docs/uncertainty.md).")
      .def_property_readonly("total_mass", &Parameters::total_mass, "torso + 2 (femur + tibia) mass, kg")
      .def_readwrite("torso", &Parameters::torso, "the torso Link (com measured upward from the hip)")
      .def_readwrite("femur", &Parameters::femur, "each femur's Link (com measured down from the hip)")
      .def_readwrite("tibia", &Parameters::tibia, "each tibia's Link (com measured down from the knee)")
      .def_readwrite("gravity", &Parameters::gravity, "m/s^2, >= 0")
      .def_readwrite("rotor_inertia", &Parameters::rotor_inertia,
                     "kg m^2 of each joint rotor (0: rotors ignored, the default)")
      .def_readwrite("gear_ratio", &Parameters::gear_ratio, "reflected rotor inertia = rotor_inertia * gear_ratio^2");

  py::class_<ImpactResult>(m, "ImpactResult", "Rigid impact of the swing foot, relabelled.")
      .def_readonly("q_plus", &ImpactResult::q_plus, "relabelled configuration (5,), rad")
      .def_readonly("dq_plus", &ImpactResult::dq_plus, "relabelled velocities right after the impact (5,), rad/s")
      .def_readonly("impulse", &ImpactResult::impulse, "(tangential, normal) ground impulse, N s")
      .def_readonly("liftoff_velocity", &ImpactResult::liftoff_velocity,
                    "velocity (x, z) of the old stance foot right after the impact");

  py::class_<PhForm>(m, "PhForm", "Port-Hamiltonian quantities at (q, p).")
      .def_readonly("T", &PhForm::T, "(5, 5), lower triangular with M^-1 = T T'")
      .def_property_readonly("dT", [](const PhForm& f) { return stack(f.dT); }, "dT/dq_i for i = 1..4, shape (4, 5, 5)")
      .def_readonly("S", &PhForm::S, "skew-symmetric gyroscopic matrix S(q, p), (5, 5)")
      .def_readonly("grad_V", &PhForm::grad_V, "dV/dq (5,), N m")
      .def_property_readonly("T_aa", [](const PhForm& f) { return partition(f).T_aa; }, "T[0:4, 0:4], (4, 4)")
      .def_property_readonly("T_au", [](const PhForm& f) { return partition(f).T_au; }, "T[4, 0:4]', the coupling row (4,)")
      .def_property_readonly("t_uu", [](const PhForm& f) { return partition(f).t_uu; }, "T[4, 4]")
      .def_property_readonly("S_aa", [](const PhForm& f) { return partition(f).S_aa; }, "S[0:4, 0:4], (4, 4)")
      .def_property_readonly("S_au", [](const PhForm& f) { return partition(f).S_au; }, "S[0:4, 4], (4,)");

  py::class_<Model>(m, "Model", "Planar five-link biped in single support (stance foot at the origin).")
      .def(py::init<const Parameters&>(), py::arg_v("parameters", Parameters::rabbit(), "Parameters.rabbit()"),
           "The model of the robot `parameters` (validated: bipedpbc.Error names a bad field).")
      .def_static("rabbit", &Model::rabbit, "The model of RABBIT.")
      .def_static("from_file", &model_from_file, "path"_a,
                  "The model of a robot description file (docs/files.md): a Model for a five-link robot, "
                  "a RobotModel (dynamics, kinematics, impact) for the others.")
      .def_property_readonly("dof", [](const Model&) { return kDof; }, "degrees of freedom (5)")
      .def_property_readonly("link_names", [](const Model&) {
             return RobotDescription::from_parameters().link_names();
           }, "links in the order of phi = A q and of link_coms")
      .def("link_coms", [](const Model& md, py::handle q) { return link_coms(md, vec_q(q, "q")); }, "q"_a,
           "Each link's centre of mass by link name (x, z), m.")
      .def_property_readonly("parameters", &Model::parameters, "the robot's Parameters")
      .def_property_readonly("angle_map", &Model::angle_map, "A in phi = A q (absolute link angles)")
      .def("absolute_angles", [](const Model& md, py::handle q) { return md.absolute_angles(vec_q(q, "q")); }, "q"_a,
           "Absolute link angles phi = A q (5,), rad: stance tibia, stance femur, torso, swing femur, swing tibia.")
      .def("points", [](const Model& md, py::handle q) {
             const Points p = md.points(vec_q(q, "q"));
             py::dict d;
             d["stance_foot"] = p.stance_foot;
             d["stance_knee"] = p.stance_knee;
             d["hip"] = p.hip;
             d["torso_top"] = p.torso_top;
             d["swing_knee"] = p.swing_knee;
             d["swing_foot"] = p.swing_foot;
             return d;
           }, "q"_a, "Named points (x, z), stance foot at the origin.")
      .def("hip", [](const Model& md, py::handle q) { return md.hip(vec_q(q, "q")); }, "q"_a, "Hip position (x, z), m.")
      .def("swing_foot", [](const Model& md, py::handle q) { return md.swing_foot(vec_q(q, "q")); }, "q"_a,
           "Swing-foot position (x, z), m.")
      .def("swing_foot_jacobian", [](const Model& md, py::handle q) { return md.swing_foot_jacobian(vec_q(q, "q")); }, "q"_a,
           "d(swing foot position)/dq (2, 5); the foot velocity is J dq.")
      .def("swing_foot_velocity", [](const Model& md, py::handle q, py::handle dq) {
             return md.swing_foot_velocity(vec_q(q, "q"), vec_q(dq, "dq"));
           }, "q"_a, "dq"_a, "Swing-foot velocity (x, z), m/s.")
      .def("center_of_mass", [](const Model& md, py::handle q) { return md.center_of_mass(vec_q(q, "q")); }, "q"_a,
           "Centre of mass (x, z), m.")
      .def("center_of_mass_jacobian", [](const Model& md, py::handle q) {
             return md.center_of_mass_jacobian(vec_q(q, "q"));
           }, "q"_a, "d(centre of mass)/dq (2, 5).")
      .def("theta", [](const Model& md, py::handle q) { return md.theta(vec_q(q, "q")); }, "q"_a,
           "Phase variable theta (rad): stance foot -> hip from the upward vertical, positive with the hip ahead.")
      .def("theta_curvature", [](const Model& md, py::handle q, py::handle v) {
             return md.theta_curvature(vec_q(q, "q"), vec_q(v, "v"));
           }, "q"_a, "v"_a, "v' (d2 theta/dq2) v")
      .def("center_of_mass_acceleration", [](const Model& md, py::handle q, py::handle dq, py::handle ddq) {
             return md.center_of_mass_acceleration(vec_q(q, "q"), vec_q(dq, "dq"), vec_q(ddq, "ddq"));
           }, "q"_a, "dq"_a, "ddq"_a, "CoM acceleration (x, z), m/s^2, for joint accelerations ddq (5,).")
      .def("stance_force", [](const Model& md, py::handle q, py::handle dq, py::handle ddq) {
             return md.stance_force(vec_q(q, "q"), vec_q(dq, "dq"), vec_q(ddq, "ddq"));
           }, "q"_a, "dq"_a, "ddq"_a, "ground reaction (tangential, normal) on the stance foot")
      .def("theta_gradient", [](const Model& md, py::handle q) { return md.theta_gradient(vec_q(q, "q")); }, "q"_a,
           "d theta/dq (5,).")
      .def("mass_matrix", [](const Model& md, py::handle q) { return md.mass_matrix(vec_q(q, "q")); }, "q"_a,
           "M(q_a) (5, 5), symmetric positive definite, independent of q5.")
      .def("mass_matrix_partials", [](const Model& md, py::handle q) {
             std::array<MatQ, 4> dM;
             md.mass_matrix_partials(vec_q(q, "q"), dM);
             return stack(dM);
           }, "q"_a, "dM/dq_i for i = 1..4, shape (4, 5, 5)")
      .def("coriolis_matrix", [](const Model& md, py::handle q, py::handle dq) {
             return md.coriolis_matrix(vec_q(q, "q"), vec_q(dq, "dq"));
           }, "q"_a, "dq"_a, "Coriolis/centrifugal matrix C(q, dq) (5, 5), dM/dt - 2C skew-symmetric.")
      .def("coriolis_vector", [](const Model& md, py::handle q, py::handle dq) {
             return md.coriolis_vector(vec_q(q, "q"), vec_q(dq, "dq"));
           }, "q"_a, "dq"_a, "C(q, dq) dq (5,), N m.")
      .def("gravity_vector", [](const Model& md, py::handle q) { return md.gravity_vector(vec_q(q, "q")); }, "q"_a,
           "G(q) = dV/dq (5,), N m.")
      .def("kinetic_energy", [](const Model& md, py::handle q, py::handle dq) {
             return md.kinetic_energy(vec_q(q, "q"), vec_q(dq, "dq"));
           }, "q"_a, "dq"_a, "Kinetic energy dq' M dq / 2, J.")
      .def("potential_energy", [](const Model& md, py::handle q) { return md.potential_energy(vec_q(q, "q")); }, "q"_a,
           "Gravitational potential energy V(q), J.")
      .def("energy", [](const Model& md, py::handle q, py::handle dq) {
             return md.energy(vec_q(q, "q"), vec_q(dq, "dq"));
           }, "q"_a, "dq"_a, "Total energy, kinetic plus potential, J.")
      .def("angular_momentum", [](const Model& md, py::handle q, py::handle dq) {
             return md.angular_momentum(vec_q(q, "q"), vec_q(dq, "dq"));
           }, "q"_a, "dq"_a, "about the stance foot, positive toward +x")
      .def("forward_dynamics", [](const Model& md, py::handle q, py::handle dq, py::handle u) {
             VecQ ddq;
             raise_if(md.forward_dynamics(vec_q(q, "q"), vec_q(dq, "dq"), vec_u(u, "u"), ddq), "forward_dynamics");
             return ddq;
           }, "q"_a, "dq"_a, "u"_a, "ddq from M ddq + C dq + G = B u")
      .def("impact", [](const Model& md, py::handle q, py::handle dq) {
             ImpactResult r;
             raise_if(md.impact(vec_q(q, "q"), vec_q(dq, "dq"), r), "impact");
             return r;
           }, "q"_a, "dq"_a, "Rigid impact of the swing foot at (q, dq), relabelled, with its validity data.")
      .def("impact_map", [](const Model& md, py::handle q, py::handle dq) {
             ImpactResult r;
             raise_if(md.impact(vec_q(q, "q"), vec_q(dq, "dq"), r), "impact_map");
             return py::make_tuple(r.q_plus, r.dq_plus);
           }, "q"_a, "dq"_a, "(q_plus, dq_plus) after the impact, relabelled")
      .def_static("relabel", [](py::handle q) { return Model::relabel(vec_q(q, "q")); }, "q"_a,
                  "q with the legs swapped (q1 <-> q2, q3 <-> q4), q5 kept (5,).")
      // ---- port-Hamiltonian form ----
      .def("cholesky_factor", [](const Model& md, py::handle q) {
             MatQ T;
             raise_if(cholesky_factor(md, vec_q(q, "q"), T), "cholesky_factor");
             return T;
           }, "q"_a, "T(q_a), lower triangular with M^-1 = T T'")
      .def("momenta", [](const Model& md, py::handle q, py::handle dq) {
             VecQ p;
             raise_if(momenta(md, vec_q(q, "q"), vec_q(dq, "dq"), p), "momenta");
             return p;
           }, "q"_a, "dq"_a, "p = T^-1 dq")
      .def("ph_form", [](const Model& md, py::handle q, py::handle p) {
             PhForm f;
             raise_if(ph_form(md, vec_q(q, "q"), vec_q(p, "p"), f), "ph_form");
             return f;
           }, "q"_a, "p"_a, "T, dT/dq, S(q, p) and grad V at (q, p), as a PhForm.")
      .def("ph_dynamics", [](const Model& md, py::handle q, py::handle p, py::handle u) {
             VecQ dq, dp;
             raise_if(ph_dynamics(md, vec_q(q, "q"), vec_q(p, "p"), vec_u(u, "u"), dq, dp), "ph_dynamics");
             return py::make_tuple(dq, dp);
           }, "q"_a, "p"_a, "u"_a, "(dq, dp) = (T p, -T' grad V + S p + T' B u)");
}

}  // namespace bipedpbc::bindings
