#!/usr/bin/env bash
# Remakes tools/constraints.txt, the lock tools/setup.sh installs from: sets up .venv-latest with
# the newest versions PyPI has (tools/setup.sh --latest), runs every test against it
# (tools/test.sh --latest), and only when they pass writes that venv's exact versions, build
# requirements and pip included, as the new lock. Review the diff, then commit it.
#   bash tools/lock.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/test.sh --latest
lock=tools/constraints.txt
{
  echo "# The exact versions tools/setup.sh installs (pip constraints): the Python packages of the"
  echo "# build and of every extra, with which the whole test suite passed on $(.venv-latest/bin/python -c 'import platform; print("Python", platform.python_version())')."
  echo "# Made by: bash tools/lock.sh (do not edit by hand). pyproject.toml keeps the lower bounds."
  .venv-latest/bin/python -m pip freeze --all --exclude bipedpbc | LC_ALL=C sort -f
} > "$lock.tmp"
mv "$lock.tmp" "$lock"
echo "lock: wrote $lock ($(grep -vc '^#' "$lock") packages)"
