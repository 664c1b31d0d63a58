#!/usr/bin/env bash
# Installs what is missing, builds in Release into build/ and runs the test suite (unit and
# integration tests, the Python package's tests and the dashboard's browser test; slow tests and benchmarks are opt-in). Works
# from any current directory.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/install-deps.sh" --python --dashboard --test
"$root/deploy/build.sh" -DSKYSEP_PYTHON=ON -DSKYSEP_DASHBOARD=ON
cd "$root/build"
ctest --output-on-failure -j "${SKYSEP_JOBS:-2}" -LE slow --timeout 300
