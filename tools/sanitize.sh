#!/usr/bin/env bash
# Sanitizer job: AddressSanitizer + UndefinedBehaviorSanitizer on a Debug build in build/asan.
#   1. the C++ library and its GoogleTest suite (plus the downstream find_package example), ctest;
#   2. the pybind11 extension bipedpbc._core built with the same flags, staged with the pure-Python
#      package in build/asan/python, and the Python suite (tests/python) run against it with the
#      sanitizer runtimes preloaded into the interpreter.
# Any sanitizer report fails the run: ASan halts on its first error, UBSan checks are compiled
# non-recoverable (and halt_on_error=1 for the rest). Leak checking is on for the C++ tests and off
# under Python (CPython keeps its interned objects and module state to the end by design).
# Run tools/setup.sh first (it makes .venv, with pybind11, pybind11-stubgen, pytest, the
# dependencies). Takes about N minutes on 2 cores; SANITIZE_SKIP_PYTHON=1 runs only step 1.
# Environment: SANITIZE_PYTEST_ARGS adds pytest arguments (say "-k model" while debugging).
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$PWD/.venv/bin:$PATH"
jobs=$(nproc 2>/dev/null || echo 2)
[ "$jobs" -le 2 ] || jobs=2  # Debug+ASan objects and tests are memory-hungry; 2 is enough
build=build/asan
stage=$PWD/$build/site  # the importable package: python/bipedpbc + the sanitized _core
# Debug keeps assertions (Eigen's malloc guard and eigen_assert) on; -O1, as the ASan manual advises,
# because Eigen at -O0 is so slow that the suite would take N times longer. SANITIZE_OPT=-O0 for
# a plain Debug build.
opt=${SANITIZE_OPT:--O1}
san="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
asan_common="halt_on_error=1:abort_on_error=0:check_initialization_order=1:strict_init_order=1"
start=$SECONDS

phase() { echo "== sanitize: $1"; }
took() { echo "== sanitize: $1 took $(( SECONDS - $2 )) s"; }

# ---- 1. C++ -------------------------------------------------------------------------------
phase "C++ build (Debug, ASan+UBSan, $build)"
t=$SECONDS
# Per-test limit 1800 s (the tolerance scan takes ~60 s in plain Debug, several times that under
# ASan); the build-time test listing also runs the sanitized executable.
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g $opt" \
  -DBIPEDPBC_BUILD_TESTS=ON -DBIPEDPBC_BUILD_PYTHON=OFF -DBIPEDPBC_BUILD_FMU=OFF \
  -DBIPEDPBC_BUILD_BENCHMARKS=OFF \
  -DCMAKE_CXX_FLAGS="$san" -DCMAKE_EXE_LINKER_FLAGS="$san" \
  -DCMAKE_SHARED_LINKER_FLAGS="$san" -DCMAKE_MODULE_LINKER_FLAGS="$san" \
  -DBIPEDPBC_TEST_TIMEOUT=1800 -DBIPEDPBC_TEST_DISCOVERY_TIMEOUT=600 >/dev/null
cmake --build "$build" -j "$jobs"
took "C++ build" "$t"

phase "C++ tests (ctest)"
t=$SECONDS
ASAN_OPTIONS="$asan_common:detect_leaks=1" \
  ctest --test-dir "$build" --output-on-failure -j "$jobs"
took "C++ tests" "$t"
cpp_total=$(( SECONDS - start ))

if [ "${SANITIZE_SKIP_PYTHON:-0}" = 1 ]; then
  echo "== sanitize: C++ part $cpp_total s; Python part skipped (SANITIZE_SKIP_PYTHON=1)"
  exit 0
fi

# ---- 2. Python ----------------------------------------------------------------------------
py_start=$SECONDS
phase "Python extension build (_core, same flags)"
python=$PWD/.venv/bin/python
cmake -S . -B "$build" -DBIPEDPBC_BUILD_PYTHON=ON -DPython_EXECUTABLE="$python" \
  -Dpybind11_DIR="$("$python" -m pybind11 --cmakedir)" >/dev/null
cmake --build "$build" -j "$jobs" --target _core

# The runtimes of the compiler that built the module, preloaded: an uninstrumented python3 loads
# the module, and ASan must come first in the process (and UBSan's runtime with it).
cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build/CMakeCache.txt")
preload="$("$cxx" -print-file-name=libasan.so):$("$cxx" -print-file-name=libubsan.so)"
for lib in ${preload//:/ }; do
  [ -f "$lib" ] || { echo "sanitize: $cxx has no sanitizer runtime $lib" >&2; exit 1; }
done
py_asan="$asan_common:detect_leaks=0"

# The typing stub (test_typing checks it) comes from the build's own rule, which imports the fresh
# module with pybind11-stubgen: so it runs with the runtimes preloaded (nothing is compiled here,
# _core is up to date).
LD_PRELOAD="$preload" ASAN_OPTIONS="$py_asan" cmake --build "$build" --target _core_stub

# Stage the package as the wheel lays it out: the sources of python/bipedpbc, then the python
# install component (_core and its stub) on top.
rm -rf "$stage"
mkdir -p "$stage"
cp -r python/bipedpbc "$stage/"
find "$stage" -name __pycache__ -prune -exec rm -rf {} +
cmake --install "$build" --component python --prefix "$stage" >/dev/null
took "Python extension build" "$py_start"

phase "Python tests (pytest tests/python, sanitized _core)"
t=$SECONDS
export PYTHONPATH="$stage${PYTHONPATH:+:$PYTHONPATH}"
export LD_PRELOAD="$preload" ASAN_OPTIONS="$py_asan"
# The tests must import the sanitized module, not the one installed in .venv.
python -c 'import sys, bipedpbc._core as c; p = c.__file__; print("sanitize: testing", p)
sys.exit(0 if p.startswith(sys.argv[1] + "/") else "sanitize: wrong bipedpbc._core imported")' "$stage"
# shellcheck disable=SC2086
python -m pytest tests/python -q -p no:cacheprovider ${SANITIZE_PYTEST_ARGS:-}
took "Python tests" "$t"
unset LD_PRELOAD

echo "== sanitize: no sanitizer report; C++ part $cpp_total s, Python part $(( SECONDS - py_start )) s," \
     "total $(( SECONDS - start )) s"
