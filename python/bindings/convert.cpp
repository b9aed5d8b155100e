#include "convert.hpp"

#include <cmath>
#include <sstream>

namespace bipedpbc::py_convert {
namespace {

py::array_t<double> as_float_array(const py::handle& obj, const char* name) {
  // Take the array in its own dtype first, so complex or non-numeric input is refused rather
  // than silently cast (numpy would drop an imaginary part with only a warning).
  py::array natural = py::array::ensure(obj);
  if (!natural) throw py::value_error(std::string(name) + " must be an array of numbers");
  const char kind = natural.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::value_error(std::string(name) + " must hold real numbers (got dtype " +
                          std::string(py::str(natural.dtype())) + ")");
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(natural);
}

std::string shape_of(const py::array& a) {
  std::ostringstream os;
  os << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) os << a.shape(i) << (a.ndim() == 1 ? "," : i + 1 < a.ndim() ? ", " : "");
  os << ")";
  return os.str();
}

void check_finite(const double* data, py::ssize_t size, const char* name) {
  for (py::ssize_t i = 0; i < size; ++i)
    if (!std::isfinite(data[i]))
      throw py::value_error(std::string(name) + " contains NaN or Inf (entry " + std::to_string(i) + ")");
}

}  // namespace

Eigen::VectorXd vector(const py::handle& obj, const char* name, int n) {
  py::array_t<double> a = as_float_array(obj, name);
  if (!a || a.ndim() != 1 || a.shape(0) != n)
    throw py::value_error(std::string(name) + " must have shape (" + std::to_string(n) + ",), got " +
                          (a ? shape_of(a) : std::string("nothing")));
  check_finite(a.data(), a.size(), name);
  return Eigen::Map<const Eigen::VectorXd>(a.data(), n);
}

Eigen::MatrixXd matrix(const py::handle& obj, const char* name, int rows, int cols, bool check_finite_values) {
  py::array_t<double> a = as_float_array(obj, name);
  if (!a || a.ndim() != 2 || a.shape(0) != rows || a.shape(1) != cols)
    throw py::value_error(std::string(name) + " must have shape (" + std::to_string(rows) + ", " +
                          std::to_string(cols) + "), got " + (a ? shape_of(a) : std::string("nothing")));
  if (check_finite_values) check_finite(a.data(), a.size(), name);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  return Eigen::Map<const RowMajor>(a.data(), rows, cols);
}

double scalar(const py::handle& obj, const char* name) {
  double v = 0;
  try {
    v = obj.cast<double>();
  } catch (const py::cast_error&) {
    throw py::value_error(std::string(name) + " must be a number");
  }
  if (!std::isfinite(v)) throw py::value_error(std::string(name) + " must be finite, got " + std::to_string(v));
  return v;
}

std::string text(const py::handle& obj, const char* name) {
  if (py::isinstance<py::bytes>(obj)) return obj.cast<std::string>();
  if (!py::isinstance<py::str>(obj)) throw py::type_error(std::string(name) + " must be str or bytes");
  // str -> UTF-8; a str that cannot be encoded (lone surrogates) is refused by name.
  PyObject* utf8 = PyUnicode_AsUTF8String(obj.ptr());
  if (!utf8) {
    PyErr_Clear();
    throw py::value_error(std::string(name) + " is not valid text (it cannot be encoded as UTF-8)");
  }
  return py::reinterpret_steal<py::bytes>(utf8).cast<std::string>();
}

std::string path(const py::handle& obj) {
  const py::object fs = py::module_::import("os").attr("fsencode")(obj);  // str, bytes or PathLike
  return fs.cast<std::string>();
}

}  // namespace bipedpbc::py_convert
