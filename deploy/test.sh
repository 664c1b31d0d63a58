#!/usr/bin/env bash
# Installs what is missing, builds in Release into build/ and runs the test suite (unit and
# integration tests and the Python package's tests; slow tests and benchmarks are opt-in). Works
# from any current directory.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/install-deps.sh" --python
"$root/deploy/build.sh" -DSKYSEP_PYTHON=ON
cd "$root/build"
ctest --output-on-failure -j "${SKYSEP_JOBS:-2}" -LE slow --timeout 300
