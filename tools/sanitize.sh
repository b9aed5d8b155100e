#!/usr/bin/env bash
# Sanitizer job: AddressSanitizer + UndefinedBehaviorSanitizer on a Debug build in build/asan.
#   1. the C++ library and its GoogleTest suite (plus the downstream find_package example), ctest;
#   2. the pybind11 extension bipedpbc._core built with the same flags, staged with the pure-Python
#      package in build/asan/site, and the Python suite (tests/python) run against it with the
#      sanitizer runtimes preloaded into the interpreter.
# Any sanitizer report fails the run: ASan halts on its first error, UBSan checks are compiled
# non-recoverable (and halt_on_error=1 for the rest). Leak checking is on for the C++ tests and off
# under Python (CPython keeps its interned objects and module state to the end by design).
# Run tools/setup.sh first (it makes .venv, with pybind11, pybind11-stubgen, pytest and the
# dependencies). About 12-13 minutes on 2 cores from scratch (C++ build 4.5 min, C++ tests 20 s,
# extension 2 min, Python tests 5-6 min); a rerun rebuilds only what changed.
# Environment: SANITIZE_SKIP_PYTHON=1 runs step 1 only; SANITIZE_PYTEST_ARGS adds pytest arguments
# (say "-k model" while debugging); SANITIZE_OPT=-O0 builds without optimisation (see below);
# SANITIZE_BUILD_DIR replaces build/asan.
set -euo pipefail

main() {
cd "$(dirname "$0")/.."
export PATH="$PWD/.venv/bin:$PATH"
local jobs
jobs=$(nproc 2>/dev/null || echo 2)
[ "$jobs" -le 2 ] || jobs=2  # Debug+ASan objects and tests are memory-hungry; 2 is enough
local build=${SANITIZE_BUILD_DIR:-build/asan}
mkdir -p "$build"
build=$(cd "$build" && pwd)
# One run at a time per build directory: a second run would relink the test executable under the
# first one's ctest. It waits here instead.
exec 9>"$build/.sanitize.lock"
flock -n 9 || { echo "== sanitize: another run is using $build; waiting for it"; flock 9; }
local stage=$build/site  # the importable package: python/bipedpbc + the sanitized _core
# Debug keeps assertions (Eigen's malloc guard, eigen_assert) on. -O1, as the ASan manual advises:
# Eigen at -O0 makes the C++ suite 25 times slower (430 s against 16 s on 2 cores) and the Python
# suite with it (the C++ suite finds nothing more at -O0). SANITIZE_OPT=-O0 for a plain Debug build.
local opt=${SANITIZE_OPT:--O1}
# -fno-sanitize=vptr: UBSan's dynamic-type check needs the typeinfo of every polymorphic class,
# and the embedded core (bipedpbc::control) is compiled without RTTI by design.
local san="-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
local asan_common="halt_on_error=1:abort_on_error=0:check_initialization_order=1:strict_init_order=1"
local start=$SECONDS t

# ---- 1. C++ -------------------------------------------------------------------------------
echo "== sanitize: C++ build (Debug $opt, ASan+UBSan, $build)"
t=$SECONDS
# Per-test limit 600 s (each test takes under 10 s here, the slowest 120 s at -O0); the listing
# of the tests at build time also runs the sanitized executable.
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g $opt" \
  -DBIPEDPBC_BUILD_TESTS=ON -DBIPEDPBC_BUILD_PYTHON=OFF -DBIPEDPBC_BUILD_FMU=OFF \
  -DBIPEDPBC_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS="$san" -DCMAKE_EXE_LINKER_FLAGS="$san" \
  -DCMAKE_SHARED_LINKER_FLAGS="$san" -DCMAKE_MODULE_LINKER_FLAGS="$san" \
  -DBIPEDPBC_TEST_TIMEOUT=600 -DBIPEDPBC_TEST_DISCOVERY_TIMEOUT=300 >/dev/null
cmake --build "$build" -j "$jobs"
echo "== sanitize: C++ build took $(( SECONDS - t )) s"

echo "== sanitize: C++ tests (ctest, leak checking on)"
t=$SECONDS
ASAN_OPTIONS="$asan_common:detect_leaks=1" ctest --test-dir "$build" --output-on-failure -j "$jobs"
echo "== sanitize: C++ tests took $(( SECONDS - t )) s"
local cpp_total=$(( SECONDS - start ))

if [ "${SANITIZE_SKIP_PYTHON:-0}" = 1 ]; then
  echo "== sanitize: no sanitizer report; C++ part $cpp_total s, Python part skipped (SANITIZE_SKIP_PYTHON=1)"
  return 0
fi

# ---- 2. Python ----------------------------------------------------------------------------
local py_start=$SECONDS
echo "== sanitize: Python extension build (_core, same flags)"
local python=$PWD/.venv/bin/python
cmake -S . -B "$build" -DBIPEDPBC_BUILD_PYTHON=ON -DPython_EXECUTABLE="$python" \
  -Dpybind11_DIR="$("$python" -m pybind11 --cmakedir)" >/dev/null
cmake --build "$build" -j "$jobs" --target _core

# The runtimes of the compiler that built the module, preloaded: python3 is not instrumented, and
# ASan's runtime must be the first library of the process (UBSan's comes with it).
local cxx preload lib
cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build/CMakeCache.txt")
preload="$("$cxx" -print-file-name=libasan.so):$("$cxx" -print-file-name=libubsan.so)"
for lib in ${preload//:/ }; do
  [ -f "$lib" ] || { echo "sanitize: $cxx has no sanitizer runtime $lib" >&2; return 1; }
done
local py_asan="$asan_common:detect_leaks=0"
# CPython's small-object allocator hides its blocks from ASan: use malloc for every object, so an
# overrun of a buffer the module writes into (a NumPy array's or a Python object's) is seen.
export PYTHONMALLOC=malloc

# The typing stub (test_typing checks it) comes from the build's own rule, which imports the fresh
# module with pybind11-stubgen, so it runs with the runtimes preloaded (nothing is compiled in
# this step: _core is up to date).
LD_PRELOAD="$preload" ASAN_OPTIONS="$py_asan" cmake --build "$build" --target _core_stub

# Stage the package as the wheel lays it out: the sources of python/bipedpbc, then the python
# install component (_core and its stub) on top.
rm -rf "$stage"
mkdir -p "$stage"
cp -r python/bipedpbc "$stage/"
find "$stage" -name __pycache__ -prune -exec rm -rf {} +
cmake --install "$build" --component python --prefix "$stage" >/dev/null
echo "== sanitize: Python extension build took $(( SECONDS - py_start )) s"

echo "== sanitize: Python tests (pytest tests/python against the sanitized _core)"
t=$SECONDS
# Left out: test_packaging, which builds examples/cpp against the .venv's own uninstrumented C++
# package (the C++ part above already builds and runs it sanitized), and test_embedded, whose
# subject is the ARM firmware (cross tools and QEMU would only run with the sanitizers preloaded),
# and test_interrupts, which runs the installed `bipedpbc` command (the .venv's module, not this one).
local skip=(
  --ignore=tests/python/test_packaging.py
  --ignore=tests/python/test_embedded.py
  --ignore=tests/python/test_interrupts.py
)
# The tests must import the sanitized module, not the one installed in .venv.
PYTHONPATH="$stage${PYTHONPATH:+:$PYTHONPATH}" LD_PRELOAD="$preload" ASAN_OPTIONS="$py_asan" python -c '
import sys, bipedpbc._core as c
print("sanitize: testing", c.__file__)
sys.exit(0 if c.__file__.startswith(sys.argv[1] + "/") else "sanitize: the wrong bipedpbc._core was imported")
' "$stage"
# The reports go to files: pytest holds file descriptor 2 while a test runs, and a sanitizer that
# halts the interpreter there would take its report with it, leaving a run that stops silently.
local logs=$build/sanitizer-logs status=0
rm -rf "$logs"
mkdir -p "$logs"
# shellcheck disable=SC2086
PYTHONPATH="$stage${PYTHONPATH:+:$PYTHONPATH}" LD_PRELOAD="$preload" ASAN_OPTIONS="$py_asan:log_path=$logs/asan" \
  UBSAN_OPTIONS="$UBSAN_OPTIONS:log_path=$logs/ubsan" \
  python -m pytest tests/python -q -p no:cacheprovider "${skip[@]}" ${SANITIZE_PYTEST_ARGS:-} || status=$?
if compgen -G "$logs/*" >/dev/null; then
  echo "== sanitize: sanitizer output from the Python tests:"
  cat "$logs"/*
  # A report fails the run even if pytest did not see it; a runtime's notes alone do not.
  if grep -q -e "ERROR: " -e "runtime error" "$logs"/*; then [ "$status" -ne 0 ] || status=1; fi
fi
if [ "$status" -ne 0 ]; then
  echo "sanitize: the Python tests failed (exit status $status)" >&2
  return "$status"
fi
echo "== sanitize: Python tests took $(( SECONDS - t )) s"

echo "== sanitize: no sanitizer report; C++ part $cpp_total s, Python part $(( SECONDS - py_start )) s," \
     "total $(( SECONDS - start )) s"
}

# The whole file is read before it runs (main), so editing it during a run is harmless.
main "$@"
exit
