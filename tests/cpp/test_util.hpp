#pragma once
// Helpers shared by the GoogleTest suite: seeded random states, central differences, a
// scaled error measure, the shipped gait and the case-study start.
#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <utility>

#include "bipedpbc/bipedpbc.hpp"

namespace bipedpbc::test {

/// Uniform draws from a fixed-seed std::mt19937, so a failure reproduces on every run. The
/// mapping to [lo, hi) is written out because std::uniform_real_distribution is not portable.
class Random {
 public:
  explicit Random(std::uint32_t seed = 20240611u) : gen_(seed) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * (gen_() / 4294967296.0); }
  Vec4 vec4(double lo, double hi) {
    Vec4 v;
    for (int i = 0; i < 4; ++i) v[i] = uniform(lo, hi);
    return v;
  }
  Vec5 vec5(double lo, double hi) {
    Vec5 v;
    for (int i = 0; i < 5; ++i) v[i] = uniform(lo, hi);
    return v;
  }

 private:
  std::mt19937 gen_;
};

/// d f(t)/dt at t = 0 by a central difference; f returns a double or a fixed-size Eigen type.
/// h = 1e-5 balances truncation (h^2 |f'''| ~ 1e-10) and round-off (eps |f| / h ~ 1e-11).
template <class F>
auto derivative(F&& f, double h = 1e-5) {
  using R = decltype(f(0.0));
  R d = (f(h) - f(-h)) / (2 * h);
  return d;
}

/// |a - b| / max(1, |b|): relative for large references, absolute near zero.
template <class A, class B>
double error(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

/// The shipped gait, found from this header's path (CMake passes absolute source paths).
inline std::string gait_path() {
  const std::string file = __FILE__;
  const auto pos = file.rfind("tests/cpp/");
  return (pos == std::string::npos ? std::string("./") : file.substr(0, pos)) +
         "python/bipedpbc/data/rabbit_T0.5_S0.4.json";
}
inline const Gait& gait() {
  static const Gait g = Gait::load(gait_path());
  return g;
}
/// The robot the shipped gait was designed for.
inline const Model& model() {
  static const Model m(gait().parameters);
  return m;
}
/// The documented off-orbit start of the case studies (python/bipedpbc/simulation.py).
inline std::pair<Vec5, Vec5> off_orbit() {
  static const std::pair<Vec5, Vec5> start = [] {
    const ZeroDynamics zd(model(), gait());
    const GaitSample s = zd.sample_at(gait().theta_plus);
    Vec5 q = s.q;
    q.head<4>() += (Vec4() << 0.02, -0.02, 0.03, 0.05).finished();
    return std::make_pair(q, Vec5(0.9 * s.dq));
  }();
  return start;
}

/// Finite-difference tolerance for error(): well above the ~1e-10 accuracy of derivative().
inline constexpr double kFdTol = 1e-7;

}  // namespace bipedpbc::test
