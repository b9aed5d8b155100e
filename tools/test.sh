#!/usr/bin/env bash
# Runs every test: the C++ suite (GoogleTest through ctest, including the downstream
# find_package example) and the Python suite (pytest). Run tools/setup.sh first.
#   bash tools/test.sh            against .venv (the locked versions of tools/constraints.txt)
#   bash tools/test.sh --latest   sets up .venv-latest with the newest versions PyPI has
#                                 (tools/setup.sh --latest) and runs the same suite against it:
#                                 a new numpy, scipy or mypy that breaks something shows here
#                                 before a user sees it. Not in CI; tools/lock.sh runs it.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=.venv build=build/cpp
case "${1:-}" in
  "") ;;
  --latest) venv=.venv-latest build=build/latest/cpp; bash tools/setup.sh --latest ;;
  *) echo "test: unknown option '$1' (the one option is --latest)" >&2; exit 2 ;;
esac
export PATH="$PWD/$venv/bin:$PATH"
start=$SECONDS
jobs=$(nproc 2>/dev/null || echo 2)

echo "== C++ tests (ctest)"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DBIPEDPBC_BUILD_TESTS=ON >/dev/null
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" --output-on-failure -j "$jobs"
echo "== C++ build and tests took $(( SECONDS - start )) s"

echo "== Python tests (pytest, $venv)"
t=$SECONDS
python -m pytest tests/python tests/fmu -q
echo "== Python tests took $(( SECONDS - t )) s"
