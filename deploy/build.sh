#!/usr/bin/env bash
# Configures and builds skysep in Release into build/ (from any current directory).
# Extra arguments go to CMake's configure step, e.g. -DSKYSEP_BUILD_BENCHMARKS=OFF.
# SKYSEP_TARGET=skysep builds only the program (no tests or benchmarks); SKYSEP_JOBS sets -j.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release "$@" > "$root/build.configure.log" \
  || { cat "$root/build.configure.log"; exit 1; }
cmake --build "$root/build" -j "${SKYSEP_JOBS:-2}" ${SKYSEP_TARGET:+--target "$SKYSEP_TARGET"}
