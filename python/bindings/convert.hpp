#pragma once
// numpy <-> fixed-size Eigen conversion with checks: a wrong shape, NaN or Inf raises
// ValueError naming the argument, instead of pybind11's generic TypeError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "bipedpbc/status.hpp"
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

namespace bipedpbc::bindings {

namespace py = pybind11;

/// Holds an object's `busy` flag for one call: its methods that release the GIL would otherwise
/// let a second thread read or reset it mid-run. RuntimeError if another thread holds it.
class ThreadGuard {
 public:
  ThreadGuard(std::atomic<bool>& busy, const char* what) : busy_(busy) {
    bool expected = false;
    if (!busy_.compare_exchange_strong(expected, true))
      throw std::runtime_error(std::string(what) + ": in use by another thread (one simulator serves one thread at a time)");
  }
  ~ThreadGuard() { busy_ = false; }
  ThreadGuard(const ThreadGuard&) = delete;
  ThreadGuard& operator=(const ThreadGuard&) = delete;

 private:
  std::atomic<bool>& busy_;
};

/// A computation that reports failure by Status raises ValueError naming it.
inline void raise_if(Status s, const char* what) {
  if (s != Status::kOk) throw py::value_error(std::string(what) + ": " + to_string(s));
}

/// The vector's elements as a numpy array that owns them (no copy): 1-d for numbers, one row an
/// element for fixed-size Eigen vectors: numpy reads the samples where the simulator wrote them.
template <class T>
py::array owned(std::vector<T>&& v) {
  auto* kept = new std::vector<T>(std::move(v));
  py::capsule owner(kept, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  const py::ssize_t n = static_cast<py::ssize_t>(kept->size());
  if constexpr (std::is_arithmetic_v<T>) {
    return py::array_t<T>({n}, {static_cast<py::ssize_t>(sizeof(T))}, kept->data(), owner);
  } else {
    static_assert(sizeof(T) == sizeof(double) * T::RowsAtCompileTime, "rows of T must be contiguous");
    const py::ssize_t m = T::RowsAtCompileTime;
    const double* first = kept->empty() ? nullptr : kept->front().data();  // no element to point into
    return py::array_t<double>({n, m}, {static_cast<py::ssize_t>(sizeof(T)), static_cast<py::ssize_t>(sizeof(double))},
                               first, owner);
  }
}

/// A simulator's record (Trajectory or BasicTrajectory<N>), moved into numpy arrays that own it.
template <class Record>
py::dict owned_trajectory(Record&& tr) {
  py::dict d;
  d["t"] = owned(std::move(tr.t));
  d["q"] = owned(std::move(tr.q));
  d["dq"] = owned(std::move(tr.dq));
  d["u"] = owned(std::move(tr.u));
  d["step"] = owned(std::move(tr.step));
  d["lyapunov"] = owned(std::move(tr.lyapunov));
  d["hip_x"] = owned(std::move(tr.hip_x));
  return d;
}

/// Samples of a gait's orbit (BasicGaitSample<N>) as a dict of arrays, one row a sample.
template <class Sample>
py::dict samples_to_dict(const std::vector<Sample>& samples) {
  const py::ssize_t n = static_cast<py::ssize_t>(samples.size());
  const py::ssize_t dof = Sample{}.q.size();
  auto vec = [n](py::ssize_t cols) { return py::array_t<double>({n, cols}); };
  py::array_t<double> theta(n), time(n), dtheta(n), ddtheta(n), zeta(n);
  py::array_t<double> q = vec(dof), dq = vec(dof), ddq = vec(dof), u = vec(dof - 1), f = vec(2), foot = vec(2);
  auto put = [](py::array_t<double>& a, py::ssize_t i, const auto& v) {
    auto r = a.template mutable_unchecked<2>();
    for (py::ssize_t k = 0; k < r.shape(1); ++k) r(i, k) = v[k];
  };
  for (py::ssize_t i = 0; i < n; ++i) {
    const Sample& s = samples[i];
    theta.mutable_at(i) = s.theta;
    time.mutable_at(i) = s.time;
    dtheta.mutable_at(i) = s.dtheta;
    ddtheta.mutable_at(i) = s.ddtheta;
    zeta.mutable_at(i) = s.zeta;
    put(q, i, s.q);
    put(dq, i, s.dq);
    put(ddq, i, s.ddq);
    put(u, i, s.u);
    put(f, i, s.stance_force);
    put(foot, i, s.swing_foot);
  }
  py::dict d;
  d["theta"] = theta; d["t"] = time; d["dtheta"] = dtheta; d["ddtheta"] = ddtheta; d["zeta"] = zeta;
  d["q"] = q; d["dq"] = dq; d["ddq"] = ddq; d["u"] = u; d["stance_force"] = f; d["swing_foot"] = foot;
  return d;
}

}  // namespace bipedpbc::bindings

