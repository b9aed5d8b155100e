// Micro-benchmarks of the model's hot functions, in ns per call.
//
// Method: each function is called in a loop over a ring of 64 random states (so the input
// changes every call and nothing can be hoisted out of the loop); one entry of each result,
// chosen by the call index, is accumulated and the sum stored in a volatile sink, so no call can
// be elided. The repetition count is calibrated so that one batch takes about --batch-ms; the
// reported figure is the median over --batches batches (min and max are shown for spread).
// Batches are short (2 ms) so that, on a shared machine, a time slice lost to another process
// (~4 ms) spoils a few batches rather than shifting the median.
// The "loop overhead" row is the same loop with no call: it is included in every other row.
//
//   bench_model [--json PATH] [--batches N] [--batch-ms MS]
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "bipedpbc/hamiltonian.hpp"
#include "bipedpbc/model.hpp"
#include "bench_util.hpp"


namespace {

using namespace bipedpbc;
using bench::Clock;
using bench::g_sink;
using bench::load_average;

constexpr int kStates = 64;  // power of two: the ring index is i & (kStates - 1)
constexpr int kMatQSize = kDof * kDof;

struct Inputs {
  std::vector<VecQ> q, dq, p;
  std::vector<VecU> u;
};

Inputs make_inputs(const Model& model) {
  std::mt19937_64 rng(20240601);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Inputs in;
  for (int k = 0; k < kStates; ++k) {
    VecQ q, dq;
    VecU u;
    // Around a walking posture: hips +-0.6 rad, knees bent 0..0.8 rad, torso +-0.3 rad.
    q << 0.6 * unit(rng), 0.6 * unit(rng), 0.4 + 0.4 * unit(rng), 0.4 + 0.4 * unit(rng),
        0.3 * unit(rng);
    for (int j = 0; j < kDof; ++j) dq[j] = 2.0 * unit(rng);
    for (int j = 0; j < kActuated; ++j) u[j] = 50.0 * unit(rng);
    VecQ p;
    if (momenta(model, q, dq, p) != Status::kOk) {
      std::fprintf(stderr, "bench_model: momenta failed at input state %d\n", k);
      std::exit(1);
    }
    in.q.push_back(q);
    in.dq.push_back(dq);
    in.u.push_back(u);
    in.p.push_back(p);
  }
  return in;
}

struct Options {
  std::string json_path;
  int batches = 51;
  double batch_ms = 2.0;
};

struct Result {
  std::string name;
  double median_ns = 0, min_ns = 0, max_ns = 0;
  long reps = 0;
  double target_ns = 0;  // 0: no target
};

template <class Body>
double run_batch(Body& body, long reps) {
  double acc = 0.0;
  const Clock::time_point t0 = Clock::now();
  for (long i = 0; i < reps; ++i) acc += body(i);
  const Clock::time_point t1 = Clock::now();
  g_sink = g_sink + acc;
  return std::chrono::duration<double, std::nano>(t1 - t0).count();
}

template <class Body>
Result measure(const char* name, Body body, const Options& opt, double target_ns = 0) {
  const double batch_ns = opt.batch_ms * 1e6;
  long reps = 64;
  double t = run_batch(body, reps);
  while (t < 0.1 * batch_ns) {  // calibrate, then scale to one batch
    reps *= 4;
    t = run_batch(body, reps);
  }
  reps = std::max(64L, static_cast<long>(reps * batch_ns / t));
  run_batch(body, reps);  // warm-up
  std::vector<double> per_call;
  for (int b = 0; b < opt.batches; ++b) per_call.push_back(run_batch(body, reps) / reps);
  std::sort(per_call.begin(), per_call.end());
  Result r;
  r.name = name;
  const std::size_t n = per_call.size();
  r.median_ns = n % 2 ? per_call[n / 2] : 0.5 * (per_call[n / 2 - 1] + per_call[n / 2]);
  r.min_ns = per_call.front();
  r.max_ns = per_call.back();
  r.reps = reps;
  r.target_ns = target_ns;
  return r;
}

void usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s [--json PATH] [--batches N] [--batch-ms MS]\n", argv0);
}

bool parse(int argc, char** argv, Options& opt) {
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--json") && has_value) {
      opt.json_path = argv[++i];
    } else if (!std::strcmp(argv[i], "--batches") && has_value) {
      opt.batches = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--batch-ms") && has_value) {
      opt.batch_ms = std::atof(argv[++i]);
    } else {
      return false;
    }
  }
  return opt.batches >= 1 && opt.batch_ms > 0;
}

const char* guard_state() {
#ifdef EIGEN_RUNTIME_NO_MALLOC
  return "on (EIGEN_RUNTIME_NO_MALLOC: one extra branch per Eigen allocation check)";
#else
  return "off";
#endif
}

bool write_json(const std::string& path, const Options& opt, const std::vector<Result>& results,
                double load_average_at_start) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  std::fprintf(f, "{\n  \"benchmark\": \"bench_model\",\n  \"unix_time\": %lld,\n",
               static_cast<long long>(std::time(nullptr)));
  std::fprintf(f, "  \"build_type\": \"%s\",\n  \"compiler\": \"%s\",\n", BIPEDPBC_BENCH_BUILD_TYPE,
               BIPEDPBC_BENCH_CXX);
  std::fprintf(f, "  \"eigen_simd\": \"%s\",\n  \"batches\": %d,\n  \"batch_ms\": %g,\n",
               Eigen::SimdInstructionSetsInUse(), opt.batches, opt.batch_ms);
  std::fprintf(f, "  \"load_average_at_start\": %.2f,\n", load_average_at_start);
  std::fprintf(f, "  \"unit\": \"ns per call\",\n  \"results\": [\n");
  for (std::size_t i = 0; i < results.size(); ++i) {
    const Result& r = results[i];
    const char* name = r.name.c_str();
    while (*name == ' ') ++name;  // the table's indentation marks a component of the row above
    std::fprintf(f,
                 "    {\"name\": \"%s\", \"component\": %s, \"median_ns\": %.2f, \"min_ns\": %.2f, "
                 "\"max_ns\": %.2f, \"reps_per_batch\": %ld, ",
                 name, name != r.name.c_str() ? "true" : "false", r.median_ns, r.min_ns, r.max_ns,
                 r.reps);
    if (r.target_ns > 0)
      std::fprintf(f, "\"target_ns\": %.0f, \"meets_target\": %s}", r.target_ns,
                   r.median_ns <= r.target_ns ? "true" : "false");
    else
      std::fprintf(f, "\"target_ns\": null}");
    std::fprintf(f, "%s\n", i + 1 < results.size() ? "," : "");
  }
  std::fprintf(f, "  ]\n}\n");
  return std::fclose(f) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (!parse(argc, argv, opt)) {
    usage(argv[0]);
    return 2;
  }
  const Model model = Model::rabbit();
  const Inputs in = make_inputs(model);
  constexpr int kMask = kStates - 1;

  std::printf("bench_model: build %s, %s, Eigen SIMD: %s, malloc guard %s\n",
              BIPEDPBC_BENCH_BUILD_TYPE, BIPEDPBC_BENCH_CXX, Eigen::SimdInstructionSetsInUse(),
              guard_state());
#ifndef NDEBUG
  std::printf("WARNING: assertions enabled (not a Release build); numbers are not meaningful\n");
#endif
  const double load = load_average();
  const unsigned cpus = std::thread::hardware_concurrency();
  std::printf("%d batches of ~%g ms each; median ns per call; load average %.2f on %u CPUs\n",
              opt.batches, opt.batch_ms, load, cpus);
  if (load > 0.5 * cpus)
    std::printf("WARNING: the machine is busy; check that median and min agree\n");
  std::printf("\n");

  std::vector<Result> results;
  results.push_back(measure("loop overhead (no call)", [&](long i) {
    const int k = static_cast<int>(i & kMask);
    return in.q[k][k % kDof];
  }, opt));
  results.push_back(measure("Model::mass_matrix", [&](long i) {
    const int k = static_cast<int>(i & kMask);
    const MatQ M = model.mass_matrix(in.q[k]);
    return M.data()[k % kMatQSize];
  }, opt));
  results.push_back(measure("  Model::coriolis_vector", [&](long i) {
    const int k = static_cast<int>(i & kMask);
    return model.coriolis_vector(in.q[k], in.dq[k])[k % kDof];
  }, opt));
  results.push_back(measure("  Model::gravity_vector", [&](long i) {
    const int k = static_cast<int>(i & kMask);
    return model.gravity_vector(in.q[k])[k % kDof];
  }, opt));
  results.push_back(measure("Model::forward_dynamics", [&](long i) {
    const int k = static_cast<int>(i & kMask);
    VecQ ddq;
    const Status s = model.forward_dynamics(in.q[k], in.dq[k], in.u[k], ddq);
    return ddq[k % kDof] + static_cast<int>(s);
  }, opt, 300.0));
  results.push_back(measure("bipedpbc::cholesky_factor", [&](long i) {
    const int k = static_cast<int>(i & kMask);
    MatQ T;
    const Status s = cholesky_factor(model, in.q[k], T);
    return T.data()[k % kMatQSize] + static_cast<int>(s);
  }, opt));
  results.push_back(measure("  Model::mass_matrix_partials", [&](long i) {
    const int k = static_cast<int>(i & kMask);
    std::array<MatQ, kActuated> dM;
    model.mass_matrix_partials(in.q[k], dM);
    return dM[k % kActuated].data()[k % kMatQSize];
  }, opt));
  results.push_back(measure("bipedpbc::ph_form (T, dT, S)", [&](long i) {
    const int k = static_cast<int>(i & kMask);
    PhForm f;
    const Status s = ph_form(model, in.q[k], in.p[k], f);
    return f.S.data()[k % kMatQSize] + f.dT[k % kActuated].data()[k % kMatQSize] + static_cast<int>(s);
  }, opt, 1000.0));
  results.push_back(measure("  bipedpbc::ph_dynamics", [&](long i) {
    const int k = static_cast<int>(i & kMask);
    VecQ dq, dp;
    const Status s = ph_dynamics(model, in.q[k], in.p[k], in.u[k], dq, dp);
    return dq[k % kDof] + dp[k % kDof] + static_cast<int>(s);
  }, opt));
  results.push_back(measure("Model::impact", [&](long i) {
    const int k = static_cast<int>(i & kMask);
    ImpactResult r;
    const Status s = model.impact(in.q[k], in.dq[k], r);
    return r.dq_plus[k % kDof] + r.impulse[k % 2] + static_cast<int>(s);
  }, opt));

  std::printf("%-32s %10s %10s %10s %10s\n", "function", "median ns", "min ns", "max ns", "target");
  for (const Result& r : results) {
    char target[32] = "";
    if (r.target_ns > 0)
      std::snprintf(target, sizeof target, "%.0f %s", r.target_ns,
                    r.median_ns <= r.target_ns ? "ok" : "MISS");
    std::printf("%-32s %10.1f %10.1f %10.1f %10s\n", r.name.c_str(), r.median_ns, r.min_ns,
                r.max_ns, target);
  }
  std::printf("(indented rows are components of the row above them; all rows include the loop "
              "overhead)\n");

  if (!opt.json_path.empty()) {
    if (!write_json(opt.json_path, opt, results, load)) {
      std::fprintf(stderr, "cannot write %s\n", opt.json_path.c_str());
      return 1;
    }
    std::printf("wrote %s\n", opt.json_path.c_str());
  }
  return 0;
}
