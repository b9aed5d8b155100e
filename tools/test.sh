#!/usr/bin/env bash
# Runs every test: the C++ suite (GoogleTest through ctest, including the downstream
# find_package example) and the Python suite (pytest). Run tools/setup.sh first.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$PWD/.venv/bin:$PATH"
jobs=$(nproc 2>/dev/null || echo 2)

echo "== C++ tests (ctest)"
cmake -S . -B build/cpp -G Ninja -DCMAKE_BUILD_TYPE=Release -DBIPEDPBC_BUILD_TESTS=ON >/dev/null
cmake --build build/cpp -j "$jobs"
ctest --test-dir build/cpp --output-on-failure -j "$jobs"

echo "== Python tests (pytest)"
python -m pytest tests/python tests/fmu -q
