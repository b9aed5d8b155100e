#!/usr/bin/env bash
# Sets up everything bipedpbc needs on a Debian machine and installs it into ./.venv:
# Debian packages (compiler, Eigen, SUNDIALS, GoogleTest, nlohmann-json), CVODE rebuilt optimized
# from Debian's source (tools/build_sundials.sh), then the Python package with its dependencies at
# the versions of tools/constraints.txt (the lock the tests pass with; tools/lock.sh remakes it).
# Safe to run again: it installs only what is missing, rebuilds what changed.
#   bash tools/setup.sh            the locked versions, into .venv (what CI and the README use)
#   bash tools/setup.sh --latest   the newest versions PyPI has, into .venv-latest, built in
#                                  build/latest (tools/test.sh --latest: drift shows there first)
set -euo pipefail
cd "$(dirname "$0")/.."
venv=.venv pins=(-c tools/constraints.txt) build=build
case "${1:-}" in
  "") ;;
  --latest) venv=.venv-latest pins=(--upgrade --upgrade-strategy eager) build=build/latest ;;
  *) echo "setup: unknown option '$1' (the one option is --latest)" >&2; exit 2 ;;
esac

debs=(g++ make dpkg-dev libeigen3-dev libsundials-dev libgtest-dev nlohmann-json3-dev valgrind
      gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm)  # the last three: the firmware test
python3 -c 'import venv, ensurepip' 2>/dev/null || debs+=(python3-venv python3-dev)
missing=()
for p in "${debs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if [ ! -x "$venv/bin/python" ]; then
  echo "setup: creating $venv"
  python3 -m venv "$venv"
fi
# pip's own status decides (pipefail); the filter only drops pip's noise about the venv's location.
pip_install() { "$venv/bin/python" -m pip install -q "${pins[@]}" "$@" 2>&1 | { grep -v '^WARNING: Location' || true; }; }
pip_install pip
# Build requirements into the venv, then build without isolation: faster on a rerun, and CMake
# finds fmpy's FMI headers in the venv's interpreter (the list is pyproject's [build-system] requires).
pip_install "scikit-build-core>=0.10" "pybind11>=2.12" "fmpy>=0.3" "pybind11-stubgen>=3" "numpy>=1.22" cmake ninja
PATH="$PWD/$venv/bin:$PATH" bash tools/build_sundials.sh  # CVODE optimized, from Debian's source
echo "setup: building and installing bipedpbc into $venv (C++ core and FMU, about two minutes)"
pip_install --no-build-isolation -C build-dir="$build/py-{wheel_tag}" ".[test,mujoco]"
# The C++ library for C++ consumers too (find_package(bipedpbc) with CMAKE_PREFIX_PATH=.venv):
# headers, archive and CMake package of the same build, installed into the venv's prefix.
"$venv/bin/cmake" --install "$(ls -d "$build"/py-*/ | head -n 1)" --component cpp --prefix "$venv" >/dev/null
"$venv/bin/python" -c 'import bipedpbc; print("setup: bipedpbc", bipedpbc.__version__, "ready", end="")'
echo " ($SECONDS s)"
