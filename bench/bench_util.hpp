#pragma once
// What the C++ benchmarks share: how they were built (set by bench/CMakeLists.txt), the clock,
// a sink that keeps results alive, and the machine's load.
#include <chrono>
#include <fstream>

#ifndef BIPEDPBC_BENCH_BUILD_TYPE
#define BIPEDPBC_BENCH_BUILD_TYPE "unknown"
#endif
#ifndef BIPEDPBC_BENCH_CXX
#define BIPEDPBC_BENCH_CXX "unknown"
#endif

namespace bench {

using Clock = std::chrono::steady_clock;

/// Results are accumulated here so that no benchmarked call can be elided.
inline volatile double g_sink = 0.0;

/// 1-minute load average (Linux), or -1. Other processes on the CPUs distort every number.
inline double load_average() {
  std::ifstream f("/proc/loadavg");
  double load = -1.0;
  return (f >> load) ? load : -1.0;
}

}  // namespace bench
