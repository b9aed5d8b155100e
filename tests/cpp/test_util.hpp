#pragma once
// Helpers shared by the GoogleTest suite: seeded random states and SPD matrices, central
// differences, a scaled error measure, the shipped gait, the case-study start and IDA-PBC with
// its default gains.
#include <algorithm>
#include <cstdint>
#include <random>
#include <string>

#include <Eigen/QR>

#include "bipedpbc/bipedpbc.hpp"

namespace bipedpbc::test {

/// Uniform draws from a fixed-seed std::mt19937, so a failure reproduces on every run. The
/// mapping to [lo, hi) is written out because std::uniform_real_distribution is not portable.
class Random {
 public:
  explicit Random(std::uint32_t seed = 20240611u) : gen_(seed) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * (gen_() / 4294967296.0); }
  VecU vec_u(double lo, double hi) {
    VecU v;
    for (int i = 0; i < kActuated; ++i) v[i] = uniform(lo, hi);
    return v;
  }
  VecQ vec_q(double lo, double hi) {
    VecQ v;
    for (int i = 0; i < kDof; ++i) v[i] = uniform(lo, hi);
    return v;
  }

 private:
  std::mt19937 gen_;
};

/// A random N x N symmetric positive definite matrix Q diag(lo..hi) Q' with eigenvalues evenly
/// spaced in [lo, hi] and Q orthogonal, from N x N uniform draws in [-1, 1) (column by column).
template <int N>
Eigen::Matrix<double, N, N> random_spd(Random& rng, double lo, double hi) {
  using Mat = Eigen::Matrix<double, N, N>;
  Mat A;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) A(i, j) = rng.uniform(-1, 1);
  const Eigen::HouseholderQR<Mat> qr(A);
  const Mat Q = qr.householderQ();
  const Eigen::Matrix<double, N, 1> ev = Eigen::Matrix<double, N, 1>::LinSpaced(lo, hi);
  return Q * ev.asDiagonal() * Q.transpose();
}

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

/// f() throws bipedpbc::Error with `words` in its message.
template <class F>
void expect_error_contains(F&& f, const std::string& words) {
  try {
    f();
  } catch (const bipedpbc::Error& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    return;
  }
  ADD_FAILURE() << "no Error thrown; expected one saying: " << words;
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
/// The documented off-orbit start of the case studies (setup.hpp), for the shipped gait.
inline const State& off_orbit() {
  static const State start = off_orbit_state(model(), gait());
  return start;
}
/// IDA-PBC on `m` with the registry's default gains (R1 = R2 = kDefaultRate I, the paper's), as
/// the concrete type.
inline IdaPbc default_ida_pbc(const Model& m = model(), const Gait& g = gait()) {
  const Gains k = controller_gains("ida-pbc", g);
  return IdaPbc(m, g, k.at("R1"), k.at("R2"));
}

/// Finite-difference tolerance for error(): well above the ~1e-10 accuracy of derivative().
inline constexpr double kFdTol = 1e-7;

}  // namespace bipedpbc::test
