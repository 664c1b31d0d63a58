#!/usr/bin/env bash
# Sets skysep up on a fresh Debian 12 machine and runs the main job. Works from any directory.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/install-deps.sh"
"$root/deploy/build.sh"
skysep="$root/build/skysep"
"$skysep" --version
echo
echo "quickstart: the effective default configuration:"
"$skysep" config
echo
echo "quickstart: training is not built yet ('skysep train' arrives with issues #4 and #5)."
