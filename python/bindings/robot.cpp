// Bindings of robot descriptions and of RobotModel<N>, one Python class for every compiled N
// (the numpy arrays take the robot's sizes).
#include <memory>
#include <variant>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bipedpbc/errors.hpp"
#include "bipedpbc/model.hpp"
#include "bipedpbc/robot_laws.hpp"
#include "bipedpbc/robot_model.hpp"
#include "bipedpbc/robot_simulator.hpp"
#include "bipedpbc/setup.hpp"
#include "bipedpbc/zero_dynamics.hpp"
#include "convert.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace bipedpbc::bindings {
namespace {

/// A RobotModel of whichever compiled size the description has.
class AnyRobotModel {
 public:
  explicit AnyRobotModel(const RobotDescription& d) : model_(make(d)) {}

  int dof() const { return std::visit([](const auto& m) { return m.kDof; }, model_); }
  const RobotDescription& description() const {
    return std::visit([](const auto& m) -> const RobotDescription& { return m.description(); }, model_);
  }
  /// f(model, n) with the model of size n.
  template <class F>
  auto visit(F&& f) const {
    return std::visit([&](const auto& m) { return f(m); }, model_);
  }

 private:
  using Variant = std::variant<RobotModel<3>, RobotModel<5>, RobotModel<7>>;
  static Variant make(const RobotDescription& d) {
    switch (d.dof()) {
      case 3: return RobotModel<3>(d);
      case 5: return RobotModel<5>(d);
      case 7: return RobotModel<7>(d);
    }
    d.validate();  // names what is wrong (a leg of more links than compiled)
    throw Error("robot '" + d.name + "': no model is compiled for " + std::to_string(d.dof()) + " degrees of freedom");
  }
  Variant model_;
};

/// A RobotLaw of the size of its model.
class AnyRobotLaw {
 public:
  AnyRobotLaw(const AnyRobotModel& model, const std::string& law, const py::handle& alpha, double theta_plus,
              double theta_minus, const py::handle& gain1, const py::handle& gain2)
      : law_(model.visit([&](const auto& md) -> Variant {
          constexpr int N = std::decay_t<decltype(md)>::kDof;
          BasicVirtualConstraints<N> c;
          c.alpha = py_convert::matrix(alpha, "alpha", N - 1, kBezierDegree + 1);
          c.theta_plus = theta_plus;
          c.theta_minus = theta_minus;
          const MatN<N - 1> k1 = py_convert::matrix(gain1, "gain1", N - 1, N - 1, false);
          const MatN<N - 1> k2 = py_convert::matrix(gain2, "gain2", N - 1, N - 1, false);
          return RobotLaw<N>(md, c, law, k1, k2);
        })) {}

  template <class F>
  auto visit(F&& f) const {
    return std::visit([&](const auto& l) { return f(l); }, law_);
  }
  int dof() const { return visit([](const auto& l) { return static_cast<int>(l.model().kDof); }); }

 private:
  using Variant = std::variant<RobotLaw<3>, RobotLaw<5>, RobotLaw<7>>;
  Variant law_;
};

/// A RobotGait of whichever compiled size.
class AnyRobotGait {
 public:
  using Variant = std::variant<RobotGait<3>, RobotGait<5>, RobotGait<7>>;
  explicit AnyRobotGait(Variant g) : gait_(std::move(g)) {}
  /// An empty gait (alpha = 0) for the robot.
  explicit AnyRobotGait(const RobotDescription& d) : gait_(empty(d)) {}

  int dof() const { return std::visit([](const auto& g) { return static_cast<int>(g.alpha.rows()) + 1; }, gait_); }
  template <class F>
  auto visit(F&& f) const {
    return std::visit([&](const auto& g) { return f(g); }, gait_);
  }
  template <class F>
  auto visit(F&& f) {
    return std::visit([&](auto& g) { return f(g); }, gait_);
  }
  static AnyRobotGait load(const std::string& path) {  // every error names the path
    switch (gait_file_dof_at(path)) {
      case 3: return AnyRobotGait(RobotGait<3>::load(path));
      case 5: return AnyRobotGait(RobotGait<5>::load(path));
      case 7: return AnyRobotGait(RobotGait<7>::load(path));
      case 0: throw Error("gait file '" + path + "' gives \"parameters\" (RABBIT's form): load it as a bipedpbc.Gait");
    }
    throw Error("gait file '" + path + "': no model is compiled for its robot");
  }
  static AnyRobotGait from_json(const std::string& text) {
    switch (gait_file_dof(text)) {
      case 3: return AnyRobotGait(RobotGait<3>::from_json(text));
      case 5: return AnyRobotGait(RobotGait<5>::from_json(text));
      case 7: return AnyRobotGait(RobotGait<7>::from_json(text));
      case 0: throw Error("gait file: it gives \"parameters\" (RABBIT's form): load it as a bipedpbc.Gait");
    }
    throw Error("gait file: no model is compiled for its robot");
  }

 private:
  static Variant empty(const RobotDescription& d) {
    d.validate();
    switch (d.dof()) {
      case 3: { RobotGait<3> g; g.robot = d; return g; }
      case 5: { RobotGait<5> g; g.robot = d; return g; }
      case 7: { RobotGait<7> g; g.robot = d; return g; }
    }
    throw Error("robot '" + d.name + "': no model is compiled for " + std::to_string(d.dof()) + " degrees of freedom");
  }
  Variant gait_;
};

/// The model of `model` and the gait of `gait` at one size (Error if they differ), to f(model, gait).
template <class F>
auto with_model_and_gait(const AnyRobotModel& model, const AnyRobotGait& gait, F&& f) {
  if (model.dof() != gait.dof())
    throw Error("the gait is for a robot with " + std::to_string(gait.dof()) + " coordinates, the model has " +
                std::to_string(model.dof()));
  return model.visit([&](const auto& md) {
    constexpr int N = std::decay_t<decltype(md)>::kDof;
    return gait.visit([&](const auto& g) {
      if constexpr (std::decay_t<decltype(g)>::Outputs::RowsAtCompileTime == N - 1) return f(md, g);
      else return decltype(f(md, std::declval<const RobotGait<N>&>()))();  // unreachable: sizes checked
    });
  });
}

/// RobotZeroDynamics of the size of its model.
class AnyRobotZeroDynamics {
 public:
  AnyRobotZeroDynamics(const AnyRobotModel& model, const AnyRobotGait& gait, int panels)
      : zd_(with_model_and_gait(model, gait, [&](const auto& md, const auto& g) -> Variant {
          constexpr int N = std::decay_t<decltype(md)>::kDof;
          return std::make_shared<RobotZeroDynamics<N>>(md, g, panels);
        })) {}
  template <class F>
  auto visit(F&& f) const {
    return std::visit([&](const auto& z) { return f(*z); }, zd_);
  }

 private:
  using Variant = std::variant<std::shared_ptr<RobotZeroDynamics<3>>, std::shared_ptr<RobotZeroDynamics<5>>,
                               std::shared_ptr<RobotZeroDynamics<7>>>;
  Variant zd_;
};

template <class M>
typename M::Vec vec(const M&, const py::handle& obj, const char* name) {
  return py_convert::vector(obj, name, M::kDof);
}

template <class Points>
py::dict named(const std::vector<std::string>& names, const Points& points) {
  py::dict d;
  for (std::size_t i = 0; i < names.size(); ++i) d[py::str(names[i])] = Eigen::Vector2d(points[i]);
  return d;
}

}  // namespace

void bind_robot(py::module_& m) {
  py::class_<LegSegment>(m, "LegSegment", "One link of a leg and the joint above it (robot description).")
      .def_readonly("name", &LegSegment::name, "link name, e.g. 'stance_femur'")
      .def_readonly("joint", &LegSegment::joint, "name of the joint to the link above, e.g. 'stance_hip'")
      .def_readonly("link", &LegSegment::link, "mass, length, com (m below the joint), inertia")
      .def_readonly("torque_limit", &LegSegment::torque_limit, "N m");

  py::class_<RobotDescription>(m, "RobotDescription",
                               "A planar point-foot biped read from a robot description file (docs/files.md).")
      .def_static("load", [](const py::object& path) { return RobotDescription::load(py_convert::path(path)); },
                  "path"_a, "Read a robot description (JSON, format 'bipedpbc-robot'); bipedpbc.Error names what is wrong.")
      .def_static("from_json", [](py::handle t) { return RobotDescription::from_json(py_convert::text(t, "robot text")); },
                  "text"_a, "Parse the JSON text of a robot description.")
      .def_static("from_parameters", &RobotDescription::from_parameters, py::arg_v("parameters", Parameters::rabbit(), "Parameters.rabbit()"),
                  "The five-link description of a Parameters set, with RABBIT's names and torque limit.")
      .def("to_json", &RobotDescription::to_json, "The description as the JSON text of its file.")
      .def("save", [](const RobotDescription& d, const py::object& path) { d.save(py_convert::path(path)); }, "path"_a,
           "Write the description file (whole or not at all).")
      .def("parameters", &RobotDescription::parameters, "The Parameters of a five-link robot (Error otherwise).")
      .def_readonly("name", &RobotDescription::name, "the robot's name")
      .def_readonly("description", &RobotDescription::description, "where the numbers come from")
      .def_readonly("torso", &RobotDescription::torso, "the torso Link (com measured up from the hip)")
      .def_readonly("stance_leg", &RobotDescription::stance_leg, "LegSegments, hip to foot")
      .def_readonly("swing_leg", &RobotDescription::swing_leg, "LegSegments, hip to foot")
      .def_readonly("gravity", &RobotDescription::gravity, "m/s^2")
      .def_readonly("friction", &RobotDescription::friction, "Coulomb coefficient at the feet")
      .def_property_readonly("dof", &RobotDescription::dof, "degrees of freedom N = 2 (links per leg) + 1")
      .def_property_readonly("coordinate_names", &RobotDescription::coordinate_names, "names of q's entries")
      .def_property_readonly("link_names", &RobotDescription::link_names, "links in the order of phi = A q")
      .def_property_readonly("point_names", &RobotDescription::point_names, "the keys of RobotModel.points")
      .def_property_readonly("torque_limits", &RobotDescription::torque_limits, "N m, in the order of u")
      .def_property_readonly("total_mass", &RobotDescription::total_mass, "kg")
      .def("__repr__", [](const RobotDescription& d) {
        return "RobotDescription(name='" + d.name + "', dof=" + std::to_string(d.dof()) + ")";
      });

  py::class_<AnyRobotModel>(m, "RobotModel",
                            "The model of any planar point-foot biped (3, 5 or 7 links) in single support: "
                            "dynamics, kinematics and impact. bipedpbc.Model is RABBIT's five-link specialization, "
                            "on which the controllers and the simulator run.")
      .def(py::init<const RobotDescription&>(), "description"_a, "The model of a described robot.")
      .def_static("from_file", [](const py::object& path) {
             return AnyRobotModel(RobotDescription::load(py_convert::path(path)));
           }, "path"_a, "The model of the robot description file at path.")
      .def_property_readonly("dof", &AnyRobotModel::dof, "degrees of freedom N")
      .def_property_readonly("description", &AnyRobotModel::description, "the RobotDescription")
      .def_property_readonly("link_names", [](const AnyRobotModel& a) { return a.description().link_names(); },
                             "links in the order of phi = A q and of link_coms")
      .def_property_readonly("angle_map", [](const AnyRobotModel& a) {
             return a.visit([](const auto& md) { return Eigen::MatrixXd(md.angle_map()); });
           }, "A in phi = A q (N, N)")
      .def("points", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return named(md.description().point_names(), md.points(vec(md, q, "q"))); });
           }, "q"_a, "Every joint and foot by name (x, z), m, stance foot at the origin.")
      .def("link_coms", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return named(md.description().link_names(), md.link_coms(vec(md, q, "q"))); });
           }, "q"_a, "Each link's centre of mass by link name (x, z), m.")
      .def("absolute_angles", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return Eigen::VectorXd(md.absolute_angles(vec(md, q, "q"))); });
           }, "q"_a, "phi = A q (N,), rad")
      .def("hip", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return md.hip(vec(md, q, "q")); });
           }, "q"_a, "Hip position (x, z), m.")
      .def("swing_foot", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return md.swing_foot(vec(md, q, "q")); });
           }, "q"_a, "Swing-foot position (x, z), m.")
      .def("swing_foot_jacobian", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return Eigen::MatrixXd(md.swing_foot_jacobian(vec(md, q, "q"))); });
           }, "q"_a, "d(swing foot)/dq (2, N)")
      .def("center_of_mass", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return md.center_of_mass(vec(md, q, "q")); });
           }, "q"_a, "Centre of mass (x, z), m.")
      .def("theta", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return md.theta(vec(md, q, "q")); });
           }, "q"_a, "Phase variable theta: stance foot -> hip from the upward vertical, rad.")
      .def("theta_gradient", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return Eigen::VectorXd(md.theta_gradient(vec(md, q, "q"))); });
           }, "q"_a, "d theta/dq (N,)")
      .def("mass_matrix", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return Eigen::MatrixXd(md.mass_matrix(vec(md, q, "q"))); });
           }, "q"_a, "M(q) (N, N), symmetric positive definite")
      .def("coriolis_matrix", [](const AnyRobotModel& a, py::handle q, py::handle dq) {
             return a.visit([&](const auto& md) {
               return Eigen::MatrixXd(md.coriolis_matrix(vec(md, q, "q"), vec(md, dq, "dq")));
             });
           }, "q"_a, "dq"_a, "C(q, dq) (N, N), dM/dt - 2C skew-symmetric")
      .def("coriolis_vector", [](const AnyRobotModel& a, py::handle q, py::handle dq) {
             return a.visit([&](const auto& md) {
               return Eigen::VectorXd(md.coriolis_vector(vec(md, q, "q"), vec(md, dq, "dq")));
             });
           }, "q"_a, "dq"_a, "C(q, dq) dq (N,)")
      .def("gravity_vector", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return Eigen::VectorXd(md.gravity_vector(vec(md, q, "q"))); });
           }, "q"_a, "G(q) = dV/dq (N,)")
      .def("kinetic_energy", [](const AnyRobotModel& a, py::handle q, py::handle dq) {
             return a.visit([&](const auto& md) { return md.kinetic_energy(vec(md, q, "q"), vec(md, dq, "dq")); });
           }, "q"_a, "dq"_a, "J")
      .def("potential_energy", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) { return md.potential_energy(vec(md, q, "q")); });
           }, "q"_a, "J, zero at the height of the stance foot")
      .def("energy", [](const AnyRobotModel& a, py::handle q, py::handle dq) {
             return a.visit([&](const auto& md) { return md.energy(vec(md, q, "q"), vec(md, dq, "dq")); });
           }, "q"_a, "dq"_a, "kinetic plus potential, J")
      .def("angular_momentum", [](const AnyRobotModel& a, py::handle q, py::handle dq) {
             return a.visit([&](const auto& md) { return md.angular_momentum(vec(md, q, "q"), vec(md, dq, "dq")); });
           }, "q"_a, "dq"_a, "about the stance foot, positive toward +x")
      .def("forward_dynamics", [](const AnyRobotModel& a, py::handle q, py::handle dq, py::handle u) {
             return a.visit([&](const auto& md) {
               using M = std::decay_t<decltype(md)>;
               typename M::Vec ddq;
               const typename M::VecU uu = py_convert::vector(u, "u", M::kActuated);
               raise_if(md.forward_dynamics(vec(md, q, "q"), vec(md, dq, "dq"), uu, ddq), "forward_dynamics");
               return Eigen::VectorXd(ddq);
             });
           }, "q"_a, "dq"_a, "u"_a, "ddq from M ddq + C dq + G = B u (u: N - 1 joint torques)")
      .def("stance_force", [](const AnyRobotModel& a, py::handle q, py::handle dq, py::handle ddq) {
             return a.visit([&](const auto& md) {
               return md.stance_force(vec(md, q, "q"), vec(md, dq, "dq"), vec(md, ddq, "ddq"));
             });
           }, "q"_a, "dq"_a, "ddq"_a, "ground reaction (tangential, normal) on the stance foot, N")
      .def("momenta", [](const AnyRobotModel& a, py::handle q, py::handle dq) {
             return a.visit([&](const auto& md) {
               typename std::decay_t<decltype(md)>::Vec p;
               raise_if(md.momenta(vec(md, q, "q"), vec(md, dq, "dq"), p), "momenta");
               return Eigen::VectorXd(p);
             });
           }, "q"_a, "dq"_a, "p = T^-1 dq, T lower triangular with M^-1 = T T'")
      .def("ph_form", [](const AnyRobotModel& a, py::handle q, py::handle p) {
             return a.visit([&](const auto& md) {
               using M = std::decay_t<decltype(md)>;
               typename M::PhForm f;
               raise_if(md.ph_form(vec(md, q, "q"), vec(md, p, "p"), f), "ph_form");
               py::array_t<double> dT({M::kActuated, M::kDof, M::kDof});
               auto r = dT.template mutable_unchecked<3>();
               for (int i = 0; i < M::kActuated; ++i)
                 for (int j = 0; j < M::kDof; ++j)
                   for (int k = 0; k < M::kDof; ++k) r(i, j, k) = f.dT[i](j, k);
               py::dict d;
               d["T"] = Eigen::MatrixXd(f.T);
               d["dT"] = dT;
               d["S"] = Eigen::MatrixXd(f.S);
               d["grad_V"] = Eigen::VectorXd(f.grad_V);
               return d;
             });
           }, "q"_a, "p"_a, "The pH form at (q, p): T, dT (N-1, N, N), S (skew), grad_V.")
      .def("ph_dynamics", [](const AnyRobotModel& a, py::handle q, py::handle p, py::handle u) {
             return a.visit([&](const auto& md) {
               using M = std::decay_t<decltype(md)>;
               typename M::Vec dq, dp;
               const typename M::VecU uu = py_convert::vector(u, "u", M::kActuated);
               raise_if(md.ph_dynamics(vec(md, q, "q"), vec(md, p, "p"), uu, dq, dp), "ph_dynamics");
               return py::make_tuple(Eigen::VectorXd(dq), Eigen::VectorXd(dp));
             });
           }, "q"_a, "p"_a, "u"_a, "(dq, dp) = (T p, -T' grad V + S p + T' B u)")
      .def("impact", [](const AnyRobotModel& a, py::handle q, py::handle dq) {
             return a.visit([&](const auto& md) {
               typename std::decay_t<decltype(md)>::Impact r;
               raise_if(md.impact(vec(md, q, "q"), vec(md, dq, "dq"), r), "impact");
               py::dict d;
               d["q_plus"] = Eigen::VectorXd(r.q_plus);
               d["dq_plus"] = Eigen::VectorXd(r.dq_plus);
               d["impulse"] = r.impulse;
               d["liftoff_velocity"] = r.liftoff_velocity;
               return d;
             });
           }, "q"_a, "dq"_a, "Rigid impact of the swing foot, relabelled: q_plus, dq_plus, impulse, liftoff_velocity.")
      .def("relabel", [](const AnyRobotModel& a, py::handle q) {
             return a.visit([&](const auto& md) {
               return Eigen::VectorXd(std::decay_t<decltype(md)>::relabel(vec(md, q, "q")));
             });
           }, "q"_a, "Swap the legs' joints, keep the torso angle.")
      .def("__repr__", [](const AnyRobotModel& a) {
        return "RobotModel('" + a.description().name + "', dof=" + std::to_string(a.dof()) + ")";
      });
}

void bind_robot_law(py::module_& m) {
  py::class_<AnyRobotLaw>(m, "RobotLaw",
                          "A control law on any RobotModel (the laws' equations of bipedpbc.Controller, with the "
                          "robot's terms); bipedpbc.RobotSimulator walks it.")
      .def(py::init<const AnyRobotModel&, const std::string&, py::handle, double, double, py::handle, py::handle>(),
           "model"_a, "law"_a, "alpha"_a, "theta_plus"_a, "theta_minus"_a, "gain1"_a, "gain2"_a,
           "law: 'ida-pbc' (gains R1, R2), 'pbc', 'io-lin' or 'pd' (Kp, Kd), each (N-1, N-1) SPD; alpha "
           "(N-1, 7) Bezier coefficients with alpha_0 the relabelled alpha_6; theta_plus < theta_minus.")
      .def_property_readonly("name", [](const AnyRobotLaw& a) { return a.visit([](const auto& l) { return std::string(l.name()); }); },
                             "the law's registry name")
      .def("compute", [](const AnyRobotLaw& a, py::handle q, py::handle dq) {
             return a.visit([&](const auto& l) {
               constexpr int N = std::decay_t<decltype(l)>::Vec::RowsAtCompileTime;
               typename RobotLaw<N>::Output o;
               raise_if(l.compute(py_convert::vector(q, "q", N), py_convert::vector(dq, "dq", N), o), "compute");
               py::dict d;
               d["u"] = Eigen::VectorXd(o.u);
               d["y"] = Eigen::VectorXd(o.y);
               d["dy"] = Eigen::VectorXd(o.dy);
               d["lyapunov"] = o.lyapunov;
               d["lyapunov_rate"] = o.lyapunov_rate;
               return d;
             });
           }, "q"_a, "dq"_a, "Torques u (N-1,), outputs y, dy, and the law's Lyapunov value and predicted rate.");
}

/// RobotSimulator of the size of its plant.
class AnyRobotSimulator {
 public:
  AnyRobotSimulator(const AnyRobotModel& plant, const AnyRobotLaw& law, const AnyRobotGait& gait,
                    const SimulationOptions& options)
      : sim_(with_model_and_gait(plant, gait, [&](const auto& md, const auto& g) -> Variant {
          constexpr int N = std::decay_t<decltype(md)>::kDof;
          if (law.dof() != N)
            throw Error("the law is for a robot with " + std::to_string(law.dof()) + " coordinates, the plant has " +
                        std::to_string(N));
          return law.visit([&](const auto& l) -> Variant {
            if constexpr (std::is_same_v<std::decay_t<decltype(l)>, RobotLaw<N>>)
              return std::make_shared<RobotSimulator<N>>(md, l, g, options);
            else
              return {};  // unreachable: sizes checked
          });
        })) {}
  /// f(simulator), holding it for this thread (ThreadGuard).
  template <class F>
  auto visit(F&& f) const {
    const ThreadGuard guard(busy_, "RobotSimulator");
    return std::visit([&](const auto& z) { return f(*z); }, sim_);
  }
  template <class F>
  auto visit(F&& f) {
    const ThreadGuard guard(busy_, "RobotSimulator");
    return std::visit([&](auto& z) { return f(*z); }, sim_);
  }

 private:
  mutable std::atomic<bool> busy_{false};
  using Variant = std::variant<std::shared_ptr<RobotSimulator<3>>, std::shared_ptr<RobotSimulator<5>>,
                               std::shared_ptr<RobotSimulator<7>>>;
  Variant sim_;
};

void bind_robot_gait(py::module_& m) {
  py::class_<AnyRobotGait>(m, "RobotGait",
                           "Virtual constraints of any biped (bipedpbc.Gait's fields, N - 1 outputs), with the "
                           "robot description it was designed for; its file is a gait file with a \"robot\" object.")
      .def(py::init<const RobotDescription&>(), "robot"_a, "An empty gait (alpha = 0) for the robot.")
      .def_property_readonly("dof", &AnyRobotGait::dof, "coordinates N of its robot")
      .def_property("alpha", [](const AnyRobotGait& a) { return a.visit([](const auto& g) { return Eigen::MatrixXd(g.alpha); }); },
                    [](AnyRobotGait& a, py::handle v) {
                      a.visit([&](auto& g) { g.alpha = py_convert::matrix(v, "alpha", static_cast<int>(g.alpha.rows()), 7); });
                    }, "Bezier coefficients (N-1, 7): rows the actuated joints, columns alpha_0..alpha_6")
      .def_property("theta_plus", [](const AnyRobotGait& a) { return a.visit([](const auto& g) { return g.theta_plus; }); },
                    [](AnyRobotGait& a, py::handle v) { a.visit([&](auto& g) { g.theta_plus = py_convert::scalar(v, "theta_plus"); }); },
                    "theta right after an impact, rad")
      .def_property("theta_minus", [](const AnyRobotGait& a) { return a.visit([](const auto& g) { return g.theta_minus; }); },
                    [](AnyRobotGait& a, py::handle v) { a.visit([&](auto& g) { g.theta_minus = py_convert::scalar(v, "theta_minus"); }); },
                    "theta right before an impact, rad, > theta_plus")
      .def_property("period", [](const AnyRobotGait& a) { return a.visit([](const auto& g) { return g.period; }); },
                    [](AnyRobotGait& a, double v) { a.visit([&](auto& g) { g.period = v; }); }, "design step period T, s")
      .def_property("step_length", [](const AnyRobotGait& a) { return a.visit([](const auto& g) { return g.step_length; }); },
                    [](AnyRobotGait& a, double v) { a.visit([&](auto& g) { g.step_length = v; }); }, "design step length S, m")
      .def_property("description", [](const AnyRobotGait& a) { return a.visit([](const auto& g) { return g.description; }); },
                    [](AnyRobotGait& a, const std::string& v) { a.visit([&](auto& g) { g.description = v; }); },
                    "free text describing the gait")
      .def_property("design_json", [](const AnyRobotGait& a) { return a.visit([](const auto& g) { return g.design_json; }); },
                    [](AnyRobotGait& a, const std::string& v) { a.visit([&](auto& g) { g.design_json = v; }); },
                    "free-form design record, JSON text")
      .def_property_readonly("robot", [](const AnyRobotGait& a) { return a.visit([](const auto& g) { return g.robot; }); },
                             "the RobotDescription the gait was designed for")
      .def("validate", [](const AnyRobotGait& a) { a.visit([](const auto& g) { g.validate(); }); },
           "Raise bipedpbc.Error naming an inconsistency.")
      .def("check_against", [](const AnyRobotGait& a, const AnyRobotModel& md, double tol) {
             with_model_and_gait(md, a, [&](const auto& model, const auto& g) { g.check_against(model, tol); return 0; });
           }, "model"_a, "tol"_a = 1e-6, "Raise bipedpbc.Error unless the gait fits the RobotModel to `tol`.")
      .def("phase", [](const AnyRobotGait& a, double th) { return a.visit([&](const auto& g) { return g.phase(th); }); }, "theta"_a,
           "s = (theta - theta+) / (theta- - theta+)")
      .def("desired", [](const AnyRobotGait& a, double th) {
             return a.visit([&](const auto& g) {
               typename std::decay_t<decltype(g)>::Outputs hd, dhd, ddhd;
               g.desired(th, hd, dhd, ddhd);
               return py::make_tuple(Eigen::VectorXd(hd), Eigen::VectorXd(dhd), Eigen::VectorXd(ddhd));
             });
           }, "theta"_a, "(h_d, dh_d/dtheta, d2h_d/dtheta2) at theta")
      .def("manifold_point", [](const AnyRobotGait& a, double th, const AnyRobotModel& md) {
             return with_model_and_gait(md, a, [&](const auto& model, const auto& g) {
               const auto p = manifold_point(model, g, th);
               return py::make_tuple(Eigen::VectorXd(p.q), Eigen::VectorXd(p.dq), Eigen::VectorXd(p.ddq));
             });
           }, "theta"_a, "model"_a, "(q, dq/dtheta, d2q/dtheta2) on the manifold of `model`")
      .def("configuration", [](const AnyRobotGait& a, double th, const AnyRobotModel& md) {
             return with_model_and_gait(md, a, [&](const auto& model, const auto& g) {
               return Eigen::VectorXd(manifold_point(model, g, th).q);
             });
           }, "theta"_a, "model"_a, "The configuration q on the manifold at theta.")
      .def_static("load", [](const py::object& path) { return AnyRobotGait::load(py_convert::path(path)); }, "path"_a, "Read a gait file with a \"robot\" object (docs/files.md).")
      .def_static("from_json", [](py::handle t) { return AnyRobotGait::from_json(py_convert::text(t, "gait text")); },
                  "text"_a, "Parse the JSON text of a gait file with a \"robot\" object.")
      .def("to_json", [](const AnyRobotGait& a) { return a.visit([](const auto& g) { return g.to_json(); }); },
           "The gait as the JSON text of a gait file.")
      .def("save", [](const AnyRobotGait& a, const py::object& path) {
             a.visit([&](const auto& g) { g.save(py_convert::path(path)); });
           }, "path"_a, "Write the gait file (whole or not at all).")
      .def_static("from_free_coefficients", [](const AnyRobotModel& md, py::handle free) {
             return md.visit([&](const auto& model) {
               constexpr int N = std::decay_t<decltype(model)>::kDof;
               return AnyRobotGait(make_invariant_gait<N>(model, py_convert::matrix(free, "free", N - 1, kBezierDegree - 1)));
             });
           }, "model"_a, "free"_a,
           "The hybrid-invariant gait with alpha_2..alpha_6 = free (N-1, 5); alpha_0, alpha_1, theta+- follow.")
      .def("__repr__", [](const AnyRobotGait& a) {
        return a.visit([](const auto& g) {
          return "RobotGait('" + g.robot.name + "', T=" + std::to_string(g.period) + ", S=" + std::to_string(g.step_length) + ")";
        });
      });

  py::class_<AnyRobotZeroDynamics>(m, "RobotZeroDynamics",
                                   "Hybrid zero dynamics of a RobotGait on a RobotModel (as bipedpbc.ZeroDynamics).")
      .def(py::init<const AnyRobotModel&, const AnyRobotGait&, int>(), "model"_a, "gait"_a, "panels"_a = 64)
      .def_property_readonly("analysis", [](const AnyRobotZeroDynamics& z) {
             return z.visit([](const auto& zd) {
               const auto& a = zd.analysis();
               auto ns = py::module_::import("types").attr("SimpleNamespace");
               py::object impact = ns("q_plus"_a = Eigen::VectorXd(a.impact.q_plus), "dq_plus"_a = Eigen::VectorXd(a.impact.dq_plus),
                                      "impulse"_a = a.impact.impulse, "liftoff_velocity"_a = a.impact.liftoff_velocity);
               return ns("periodic"_a = a.periodic, "delta2"_a = a.delta2, "zeta_minus"_a = a.zeta_minus,
                         "zeta_plus"_a = a.zeta_plus, "w_minus"_a = a.w_minus, "zeta_margin"_a = a.zeta_margin,
                         "inertia_min"_a = a.inertia_min, "period"_a = a.period, "step_length"_a = a.step_length,
                         "invariance_error"_a = a.invariance_error, "impact"_a = impact,
                         "q_minus"_a = Eigen::VectorXd(a.q_minus), "dq_minus"_a = Eigen::VectorXd(a.dq_minus));
             });
           }, "the analysis, with HzdAnalysis's attribute names")
      .def("poincare_map", [](const AnyRobotZeroDynamics& z, double zm) { return z.visit([&](const auto& zd) { return zd.poincare_map(zm); }); },
           "zeta_minus"_a, "zeta- of the next step; NaN if theta stops before theta-.")
      .def("zeta", [](const AnyRobotZeroDynamics& z, double th, double zp) { return z.visit([&](const auto& zd) { return zd.zeta(th, zp); }); },
           "theta"_a, "zeta_plus"_a, "zeta(theta) = zeta+ - W(theta)")
      .def("inertia", [](const AnyRobotZeroDynamics& z, double th) { return z.visit([&](const auto& zd) { return zd.inertia(th); }); },
           "theta"_a, "I(theta) = sigma / dtheta, kg m^2")
      .def("acceleration", [](const AnyRobotZeroDynamics& z, double th, double dth) {
             return z.visit([&](const auto& zd) { return zd.acceleration(th, dth); });
           }, "theta"_a, "dtheta"_a, "d2 theta/dt2 on the manifold")
      .def("sample", [](const AnyRobotZeroDynamics& z, int n) { return z.visit([&](const auto& zd) { return samples_to_dict(zd.sample(n)); }); },
           "n"_a, "n samples of the orbit uniform in theta (as ZeroDynamics.sample)")
      .def("sample_at_thetas", [](const AnyRobotZeroDynamics& z, const std::vector<double>& thetas) {
             return z.visit([&](const auto& zd) {
               std::vector<typename std::decay_t<decltype(zd)>::Sample> s;
               for (double th : thetas) s.push_back(zd.sample_at(th));
               return samples_to_dict(s);
             });
           }, "thetas"_a, "samples at given theta values (time not filled)");
}

void bind_robot_simulator(py::module_& m) {
  m.def("gait_file_dof", [](const py::object& path) { return gait_file_dof_at(py_convert::path(path)); },
        "path"_a, "The coordinates of the robot of a gait file with \"robot\" (a RobotGait's), 0 for RABBIT's form "
                  "(\"parameters\", a Gait's).");
  m.def("robot_gains", [](const std::string& name, const AnyRobotModel& model, const AnyRobotGait& gait, double rate) {
        return with_model_and_gait(model, gait, [&](const auto& md, const auto& g) {
          constexpr int N = std::decay_t<decltype(md)>::kDof;
          const RobotGains<N> k = robot_gains<N>(name, md, g, rate);
          return py::make_tuple(Eigen::MatrixXd(k.gain1), Eigen::MatrixXd(k.gain2));
        });
      }, "name"_a, "model"_a, "gait"_a, "rate"_a = kDefaultRate,
      "(gain1, gain2) of the registry's law `name` on any robot at tuning rate `rate`, by its rule.");
  m.def("off_orbit_state", [](const AnyRobotModel& model, const AnyRobotGait& gait, py::handle q_offset,
                                    double velocity_scale) {
        return with_model_and_gait(model, gait, [&](const auto& md, const auto& g) {
          constexpr int N = std::decay_t<decltype(md)>::kDof;
          const VecN<N - 1> offset =
              q_offset.is_none() ? case_study_offset<N>() : VecN<N - 1>(py_convert::vector(q_offset, "q_offset", N - 1));
          const RobotState<N> x = robot_off_orbit_state<N>(md, g, offset, velocity_scale);
          return py::make_tuple(Eigen::VectorXd(x.q), Eigen::VectorXd(x.dq));
        });
      }, "model"_a, "gait"_a, "q_offset"_a = py::none(), "velocity_scale"_a = kCaseStudyVelocityScale,
      "The case studies' off-orbit start of any robot (setup.hpp): the orbit state at theta+ with the joints "
      "offset by q_offset (default: the hips by (0.02, -0.02) rad, every joint below by 0.03 (stance) and "
      "0.05 (swing)) and the velocity scaled.");
  m.def("orbit_state", [](const AnyRobotModel& model, const AnyRobotGait& gait, py::object theta_or_none) {
        return with_model_and_gait(model, gait, [&](const auto& md, const auto& g) {
          constexpr int N = std::decay_t<decltype(md)>::kDof;
          const double theta = theta_or_none.is_none() ? g.theta_plus : theta_or_none.cast<double>();
          const RobotState<N> x = robot_orbit_state<N>(md, g, theta);
          return py::make_tuple(Eigen::VectorXd(x.q), Eigen::VectorXd(x.dq));
        });
      }, "model"_a, "gait"_a, "theta"_a = py::none(),
      "(q, dq) on the gait's periodic orbit of any robot at theta (default theta+).");

  py::class_<AnyRobotSimulator>(m, "RobotSimulator",
                                "Hybrid simulation of any robot under a RobotLaw on CVODE (robot_simulator.hpp): "
                                "impacts and falls by root-finding, a sampled (restarted at every instant) or "
                                "continuous controller. Real-robot conditions are bipedpbc.Simulator's (RABBIT).")
      .def(py::init<const AnyRobotModel&, const AnyRobotLaw&, const AnyRobotGait&, const SimulationOptions&>(),
           "plant"_a, "law"_a, "gait"_a, py::arg_v("options", SimulationOptions{}, "SimulationOptions()"),
           "A closed loop of `plant` and `law` (copied) tracking `gait`.")
      .def("reset", [](AnyRobotSimulator& s, py::handle q0, py::handle dq0) {
             s.visit([&](auto& sim) {
               constexpr int N = std::decay_t<decltype(sim.q())>::RowsAtCompileTime;
               sim.reset(py_convert::vector(q0, "q0", N), py_convert::vector(dq0, "dq0", N));
             });
           }, "q0"_a, "dq0"_a, "Starts at (q0, dq0) at t = 0.")
      .def("run", [](AnyRobotSimulator& s) {
             return s.visit([](auto& sim) {
               // A tenth of a second at a time, the GIL released (the simulator owns its plant and
               // law), so that Ctrl-C stops it between two pieces (KeyboardInterrupt).
               Outcome out = sim.outcome();
               while (out == Outcome::kRunning) {
                 {
                   py::gil_scoped_release free;
                   out = sim.advance_to(sim.time() + 0.1);
                 }
                 if (PyErr_CheckSignals() != 0) throw py::error_already_set();
               }
               return out;
             });
           }, "Runs until options.steps impacts, a fall or a failure; returns the Outcome. Ctrl-C stops it "
              "within a tenth of a simulated second (KeyboardInterrupt; the run so far stays readable).")
      .def_property_readonly("outcome", [](const AnyRobotSimulator& s) { return s.visit([](const auto& sim) { return sim.outcome(); }); })
      .def_property_readonly("reason", [](const AnyRobotSimulator& s) { return s.visit([](const auto& sim) { return sim.reason(); }); })
      .def_property_readonly("time", [](const AnyRobotSimulator& s) { return s.visit([](const auto& sim) { return sim.time(); }); })
      .def_property_readonly("stats", [](const AnyRobotSimulator& s) { return s.visit([](const auto& sim) { return sim.stats(); }); })
      .def_property_readonly("solver_steps", [](const AnyRobotSimulator& s) { return s.visit([](const auto& sim) { return sim.solver_steps(); }); })
      .def_property_readonly("rhs_evaluations", [](const AnyRobotSimulator& s) { return s.visit([](const auto& sim) { return sim.rhs_evaluations(); }); })
      .def_property_readonly("solver_restarts", [](const AnyRobotSimulator& s) { return s.visit([](const auto& sim) { return sim.solver_restarts(); }); })
      .def_property_readonly("steps", [](const AnyRobotSimulator& s) {
             return s.visit([](const auto& sim) {
               py::list out;
               for (const auto& r : sim.steps()) {
                 py::dict d;
                 d["index"] = r.index; d["t_start"] = r.t_start; d["t_impact"] = r.t_impact; d["period"] = r.period;
                 d["length"] = r.length; d["lyapunov_before"] = r.lyapunov_before; d["lyapunov_after"] = r.lyapunov_after;
                 d["impulse"] = r.impulse; d["liftoff_velocity"] = r.liftoff_velocity;
                 d["q_minus"] = Eigen::VectorXd(r.q_minus); d["dq_minus"] = Eigen::VectorXd(r.dq_minus);
                 d["q_plus"] = Eigen::VectorXd(r.q_plus); d["dq_plus"] = Eigen::VectorXd(r.dq_plus);
                 out.append(d);
               }
               return out;
             });
           }, "a dict for every completed step (StepRecord's fields)")
      .def("take_trajectory", [](AnyRobotSimulator& s) {
             return s.visit([](auto& sim) { return owned_trajectory(sim.take_trajectory()); });
           }, "The recorded samples as numpy arrays (moved out: the record starts again empty).");
}

py::object model_from_file(const py::object& path) {
  RobotDescription d = RobotDescription::load(py_convert::path(path));
  if (d.dof() == 5) return py::cast(Model(d.parameters()));
  return py::cast(AnyRobotModel(d));
}

py::dict link_coms(const Model& md, const VecQ& q) {
  const RobotModel<5> g(RobotDescription::from_parameters(md.parameters()));
  return named(g.description().link_names(), g.link_coms(q));
}

}  // namespace bipedpbc::bindings
