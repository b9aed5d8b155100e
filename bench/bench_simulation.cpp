// The closed loop in C++: one control step of each controller (ns per call) and the 20-step
// walk of case study I (IDA-PBC, nominal RABBIT, the shipped gait, the documented off-orbit start
// off_orbit_state of setup.hpp, 1 ms hold, record off), wall time per run. The controllers have
// the registry's default gains.
//
// Method: controllers as in bench_model (a ring of 64 states, here taken along a simulated walk,
// the median over batches of about 2 ms). Simulations: the same Simulator is reset and run
// --runs times; median and min of the wall time, with CVODE's steps and right-hand-side
// evaluations per 1 ms hold interval, for the default set-up (CVODE keeps its history across the
// control instants), for restart_at_samples (CVodeReInit at every instant), and for continuous
// control.
//
// Then the other shipped robots on RobotSimulator<N> (robot_simulator.hpp), and RABBIT's
// description on RobotSimulator<5> beside Simulator with restart_at_samples, the same closed loop:
// the 20-step IDA-PBC walk from the case studies' start, 1 ms hold, and RobotLaw<N>'s control step.
//
// CPU time (the thread's) is given beside wall time: the machine may be shared.
// --walk-only times the default walk alone, --laws-only the control steps alone (each for a
// profiler too: valgrind --tool=callgrind).
//
//   bench_simulation [--json PATH] [--runs N] [--gait FILE] [--walk-only | --laws-only]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "bench_util.hpp"
#include "bipedpbc/bipedpbc.hpp"

#ifndef BIPEDPBC_BENCH_GAIT
#define BIPEDPBC_BENCH_GAIT "python/bipedpbc/data/rabbit_T0.5_S0.4.json"
#endif

namespace {

using namespace bipedpbc;
using bench::Clock;
using bench::g_sink;
using bench::load_average;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// ns per call of a controller over a ring of states; median of 51 batches of ~2 ms.
double controller_ns(const Controller& c, const std::vector<VecQ>& q, const std::vector<VecQ>& dq) {
  const size_t n = q.size();
  auto batch = [&](long reps) {
    ControlOutput out;
    double acc = 0;
    const auto t0 = Clock::now();
    for (long i = 0; i < reps; ++i) {
      c.compute(q[i % n], dq[i % n], out);
      acc += out.u[i % kActuated];
    }
    const double s = seconds_since(t0);
    g_sink = g_sink + acc;
    return s;
  };
  long reps = 64;
  while (batch(reps) < 2e-3) reps *= 2;
  std::vector<double> ns;
  for (int b = 0; b < 51; ++b) ns.push_back(batch(reps) * 1e9 / static_cast<double>(reps));
  return median(ns);
}

struct SimResult {
  std::string name;
  double median_ms = 0, min_ms = 0, median_cpu_ms = 0;
  double steps_per_interval = 0, rhs_per_interval = 0;
  double simulated_s = 0;
  std::string outcome;
};

SimResult time_simulation(const char* name, const Model& plant, const Controller& c, SimulationOptions opt,
                          const VecQ& q0, const VecQ& dq0, int runs) {
  opt.record = false;
  Simulator sim(plant, c, opt);
  std::vector<double> ms, cpu_ms;
  long steps = 0, rhs = 0;
  for (int r = 0; r < runs; ++r) {
    const long steps0 = sim.solver_steps(), rhs0 = sim.rhs_evaluations();
    sim.reset(q0, dq0);
    const auto t0 = Clock::now();
    const double c0 = thread_cpu_seconds();
    sim.run();
    cpu_ms.push_back((thread_cpu_seconds() - c0) * 1e3);
    ms.push_back(seconds_since(t0) * 1e3);
    steps = sim.solver_steps() - steps0;
    rhs = sim.rhs_evaluations() - rhs0;
  }
  SimResult s;
  s.name = name;
  s.median_ms = median(ms);
  s.min_ms = *std::min_element(ms.begin(), ms.end());
  s.median_cpu_ms = median(cpu_ms);
  s.simulated_s = sim.time();
  const double intervals = sim.time() / 1e-3;
  s.steps_per_interval = static_cast<double>(steps) / intervals;
  s.rhs_per_interval = static_cast<double>(rhs) / intervals;
  s.outcome = sim.reason();
  return s;
}

// The 20-step IDA-PBC walk of the robot of `gait_file` on RobotSimulator<N> and its control step.
template <int N>
void time_robot(const std::string& gait_file, int runs, const char* label) {
  const RobotGait<N> gait = RobotGait<N>::load(gait_file);
  const RobotModel<N> model(gait.robot);
  const RobotGains<N> k = robot_gains<N>("ida-pbc", model, gait);
  const RobotLaw<N> law(model, gait, "ida-pbc", k.gain1, k.gain2);
  const RobotState<N> x = robot_off_orbit_state<N>(model, gait);
  SimulationOptions opt;
  opt.record = false;
  RobotSimulator<N> sim(model, law, gait, opt);
  std::vector<double> ms, cpu_ms;
  for (int r = 0; r < runs; ++r) {
    sim.reset(x.q, x.dq);
    const auto t0 = Clock::now();
    const double c0 = thread_cpu_seconds();
    sim.run();
    cpu_ms.push_back((thread_cpu_seconds() - c0) * 1e3);
    ms.push_back(seconds_since(t0) * 1e3);
  }
  // The control step over states of the walk's first step (a ring of 64 on the orbit's path).
  const RobotZeroDynamics<N> zd(model, gait);
  std::vector<VecN<N>> q, dq;
  for (const auto& s : zd.sample(64)) {
    q.push_back(s.q + 0.01 * VecN<N>::Ones());
    dq.push_back(s.dq);
  }
  typename RobotLaw<N>::Output out;
  long reps = 64;
  auto batch = [&](long n) {
    double acc = 0;
    const auto t0 = Clock::now();
    for (long i = 0; i < n; ++i) {
      law.compute(q[i % 64], dq[i % 64], out);
      acc += out.u[0];
    }
    g_sink = g_sink + acc;
    return seconds_since(t0);
  };
  while (batch(reps) < 2e-3) reps *= 2;
  std::vector<double> ns;
  for (int b = 0; b < 51; ++b) ns.push_back(batch(reps) * 1e9 / static_cast<double>(reps));
  std::printf("%-34s %10.2f %10.2f %10.0f  %s\n", label, median(ms), median(cpu_ms), median(ns), sim.reason().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  std::string json, gait_file = BIPEDPBC_BENCH_GAIT;
  int runs = 15;
  bool walk_only = false, laws_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json" && i + 1 < argc) json = argv[++i];
    else if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (a == "--gait" && i + 1 < argc) gait_file = argv[++i];
    else if (a == "--walk-only") walk_only = true;
    else if (a == "--laws-only") laws_only = true;
    else {
      std::fprintf(stderr, "usage: %s [--json PATH] [--runs N] [--gait FILE] [--walk-only | --laws-only]\n",
                   argv[0]);
      return 2;
    }
  }
  Gait gait;
  try {
    gait = Gait::load(gait_file);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_simulation: %s\n", e.what());
    return 1;
  }
  const Model model(gait.parameters);
  const State start = off_orbit_state(model, gait);
  const VecQ &q0 = start.q, &dq0 = start.dq;

  const double load = load_average();
  const unsigned cpus = std::thread::hardware_concurrency();
  std::printf("bench_simulation: build %s, %s; load average %.2f on %u CPUs\n", BIPEDPBC_BENCH_BUILD_TYPE,
              BIPEDPBC_BENCH_CXX, load, cpus);
#ifndef NDEBUG
  std::printf("WARNING: assertions enabled (not a Release build); numbers are not meaningful\n");
#endif
  if (load > 0.5 * cpus) std::printf("WARNING: the machine is busy; check that median and min agree\n");

  const std::unique_ptr<Controller> ida = make_controller("ida-pbc", model, gait);
  if (walk_only) {
    const SimResult r = time_simulation("1 ms hold (default)", model, *ida, SimulationOptions{}, q0, dq0, runs);
    std::printf("20-step walk, 1 ms hold: median %.2f ms wall, %.2f ms CPU (%s)\n", r.median_ms, r.median_cpu_ms,
                r.outcome.c_str());
    return 0;
  }
  const std::unique_ptr<Controller> pbc = make_controller("pbc", model, gait);
  const std::unique_ptr<Controller> iol = make_controller("io-lin", model, gait);

  // States along the first step of the walk, for the controller ring.
  std::vector<VecQ> ring_q, ring_dq;
  {
    SimulationOptions opt;
    opt.steps = 1;
    Simulator sim(model, *ida, opt);
    sim.reset(q0, dq0);
    sim.run();
    const Trajectory& tr = sim.trajectory();
    for (size_t i = 0; i < tr.q.size(); i += std::max<size_t>(1, tr.q.size() / 64)) {
      ring_q.push_back(tr.q[i]);
      ring_dq.push_back(tr.dq[i]);
    }
  }
  struct Row { const char* name; double ns; double target; };
  const Row rows[] = {{"IdaPbc::compute", controller_ns(*ida, ring_q, ring_dq), 350},
                      {"PassivityHzd::compute", controller_ns(*pbc, ring_q, ring_dq), 250},
                      {"IoLinearization::compute", controller_ns(*iol, ring_q, ring_dq), 250}};
  std::printf("\ntargets: absolute, for the Intel Xeon where commit 3986456 took 540, 280, 385 ns and 24 ms\n"
              "(elsewhere, compare with 3986456 in the same sitting: bench/README.md)\n");
  std::printf("\n%-28s %10s %10s\n", "controller step", "ns/call", "target");
  for (const Row& r : rows)
    std::printf("%-28s %10.0f %10s\n", r.name, r.ns,
                r.target > 0 ? (std::string("<= ") + std::to_string(static_cast<int>(r.target)) +
                                (r.ns <= r.target ? " ok" : " MISS")).c_str() : "");
  if (laws_only) return 0;

  SimulationOptions hold, restart, continuous, real, lag;
  restart.restart_at_samples = true;
  continuous.control_period = 0.0;
  // Every real-robot switch on but the lag, mild enough that the walk from the orbit completes its
  // 20 steps (docs/hardware.md); and the lag alone, which restarts CVODE at every instant.
  real.actuators.torque_limit = 150.0;
  real.actuators.rate_limit = 1e5;
  real.enforce_friction = true;
  real.friction = 0.8;
  real.sensing.encoder_resolution = 1e-6;
  real.sensing.noise_std = 1e-6;
  real.sensing.delay_samples = 1;
  real.sensing.velocity = VelocitySource::kFiltered;
  real.sensing.velocity_cutoff = 3000.0;
  lag.actuators.time_constant = 1e-3;
  const State orbit = orbit_state(model, gait, gait.theta_plus);
  const SimResult sims[] = {
      time_simulation("1 ms hold (default)", model, *ida, hold, q0, dq0, runs),
      time_simulation("1 ms hold, restart_at_samples", model, *ida, restart, q0, dq0, runs),
      time_simulation("continuous control", model, *ida, continuous, q0, dq0, runs),
      time_simulation("from the orbit, ideal", model, *ida, hold, orbit.q, orbit.dq, runs),
      time_simulation("from the orbit, real robot", model, *ida, real, orbit.q, orbit.dq, runs),
      time_simulation("from the orbit, motor lag", model, *ida, lag, orbit.q, orbit.dq, runs)};
  constexpr size_t kSims = sizeof sims / sizeof *sims;
  std::printf("\n20-step walk, IdaPbc, rtol = atol = 1e-8, %d runs (target for the 1 ms hold: <= 12 ms CPU)\n", runs);
  std::printf("%-32s %10s %10s %10s %12s %12s %10s\n", "set-up", "median ms", "min ms", "CPU ms", "steps/1ms",
              "rhs/1ms", "sim s");
  for (const SimResult& r : sims)
    std::printf("%-32s %10.2f %10.2f %10.2f %12.2f %12.2f %10.3f  %s\n", r.name.c_str(), r.median_ms, r.min_ms,
                r.median_cpu_ms, r.steps_per_interval, r.rhs_per_interval, r.simulated_s, r.outcome.c_str());
  std::printf("1 ms hold: %s\n", sims[0].median_cpu_ms <= 12 ? "ok" : "MISS");
  const double extra = sims[4].median_ms / sims[3].median_ms - 1.0;
  std::printf("real-robot conditions: %+.1f %% against the ideal walk from the orbit (target <= +10 %%): %s\n",
              100 * extra, extra <= 0.10 ? "ok" : "MISS");

  const std::string data = gait_file.substr(0, gait_file.find_last_of('/') + 1);
  std::printf("\nAny robot: RobotSimulator<N>, IDA-PBC, 1 ms hold (restarted at every instant), %d runs\n", runs);
  std::printf("%-34s %10s %10s %10s\n", "robot", "median ms", "CPU ms", "law ns");
  try {
    RobotGait<5> rabbit;
    static_cast<BasicVirtualConstraints<5>&>(rabbit) = gait;
    rabbit.period = gait.period;
    rabbit.step_length = gait.step_length;
    rabbit.robot = RobotDescription::from_parameters(gait.parameters);
    const std::string rabbit_file = "/tmp/bench_simulation_rabbit_gait.json";
    rabbit.save(rabbit_file);
    time_robot<5>(rabbit_file, runs, "rabbit (RobotModel<5>)");
    time_robot<3>(data + "three_link_T0.6_S0.6.json", runs, "three_link");
    time_robot<7>(data + "seven_link_T0.5_S0.4.json", runs, "seven_link");
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_simulation: the other robots: %s\n", e.what());
    return 1;
  }

  if (!json.empty()) {
    std::ofstream out(json);
    out << "{\n  \"build\": \"" << BIPEDPBC_BENCH_BUILD_TYPE << "\", \"compiler\": \"" << BIPEDPBC_BENCH_CXX
        << "\", \"load_average\": " << load << ",\n  \"controller_ns\": {";
    for (size_t i = 0; i < 3; ++i) out << (i ? ", " : "") << "\"" << rows[i].name << "\": " << rows[i].ns;
    out << "},\n  \"simulation\": [";
    for (size_t i = 0; i < kSims; ++i)
      out << (i ? "," : "") << "\n    {\"setup\": \"" << sims[i].name << "\", \"median_ms\": " << sims[i].median_ms
          << ", \"min_ms\": " << sims[i].min_ms << ", \"median_cpu_ms\": " << sims[i].median_cpu_ms
          << ", \"steps_per_interval\": " << sims[i].steps_per_interval
          << ", \"rhs_per_interval\": " << sims[i].rhs_per_interval << ", \"simulated_s\": " << sims[i].simulated_s
          << "}";
    out << "\n  ]\n}\n";
  }
  return 0;
}
