#pragma once
// numpy <-> fixed-size Eigen conversion with checks: a wrong shape, NaN or Inf raises
// ValueError naming the argument, instead of pybind11's generic TypeError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "bipedpbc/types.hpp"

namespace bipedpbc::py_convert {

namespace py = pybind11;

/// Reads a finite float vector of length n named `name`.
Eigen::VectorXd vector(const py::handle& obj, const char* name, int n);
/// Reads a float matrix of shape (rows, cols) named `name`; finite unless check_finite is false
/// (for values the library validates itself, such as gains).
Eigen::MatrixXd matrix(const py::handle& obj, const char* name, int rows, int cols, bool check_finite = true);
/// Reads a finite float.
double scalar(const py::handle& obj, const char* name);

/// The text of a file given as str or bytes (bytes are passed through: the readers check them).
std::string text(const py::handle& obj, const char* name);
/// A path given as str, bytes or os.PathLike.
std::string path(const py::handle& obj);

inline VecQ vec_q(const py::handle& obj, const char* name) { return vector(obj, name, kDof); }
inline VecU vec_u(const py::handle& obj, const char* name) { return vector(obj, name, kActuated); }

}  // namespace bipedpbc::py_convert
