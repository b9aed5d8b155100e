// bipedpbc._core: the compiled part of the Python package (re-exported by bipedpbc/__init__.py).
#include <pybind11/pybind11.h>

#include "bipedpbc/errors.hpp"
#include "bipedpbc/version.hpp"

namespace py = pybind11;

namespace bipedpbc::bindings {
void bind_model(py::module_& m);
void bind_gait(py::module_& m);
void bind_control(py::module_& m);
void bind_robot(py::module_& m);
void bind_robot_law(py::module_& m);
void bind_robot_gait(py::module_& m);
void bind_robot_simulator(py::module_& m);
}

PYBIND11_MODULE(_core, m) {
  m.doc() = "bipedpbc compiled core: biped model, port-Hamiltonian form";
  m.attr("__version__") = bipedpbc::kVersion;
  // bipedpbc::Error (bad parameters, files, gains) surfaces as bipedpbc.Error, a ValueError.
  py::register_exception<bipedpbc::Error>(m, "Error", PyExc_ValueError).doc() =
      "Bad parameters, files, gains or options, raised by the library (a ValueError).";
  bipedpbc::bindings::bind_model(m);
  bipedpbc::bindings::bind_robot(m);
  bipedpbc::bindings::bind_robot_law(m);
  bipedpbc::bindings::bind_gait(m);
  bipedpbc::bindings::bind_robot_gait(m);
  bipedpbc::bindings::bind_control(m);
  bipedpbc::bindings::bind_robot_simulator(m);  // after SimulationOptions
}
