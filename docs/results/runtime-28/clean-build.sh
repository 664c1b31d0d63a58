#!/usr/bin/env bash
# Issue #28: clean builds of BEFORE (a commit) and of this tree, back to back on one machine,
# each into an empty directory with the README's options: after, before, after, before (the
# first pair also builds the rest: tests, benchmarks, the Python module). Run with nothing else
# running; writes one line per build to OUT (seconds: configure, `skysep`, the rest).
#   docs/results/runtime-28/clean-build.sh BEFORE_COMMIT OUT
# With COMPILE_TIMES=1, each compile is timed too (compile-times.sh, lines in OUT.units).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
before="$1"; out="$(realpath "$2")"; : > "$out"
src_before="$(mktemp -d /tmp/skysep-before.XXXX)"
git -C "$root" worktree add --detach "$src_before" "$before" > /dev/null
trap 'git -C "$root" worktree remove --force "$src_before"' EXIT
launcher=()
if [ "${COMPILE_TIMES:-0}" = 1 ]; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER="$root/docs/results/runtime-28/compile-times.sh")
  export COMPILE_TIMES_LOG="$out.units"; : > "$COMPILE_TIMES_LOG"
fi
one() {  # NAME SRC [rest]
  local b="/tmp/skysep-clean-$1"; rm -rf "$b"
  local s c k r
  s=$(date +%s.%N)
  cmake -S "$2" -B "$b" -DCMAKE_BUILD_TYPE=Release -DSKYSEP_PYTHON=ON -DSKYSEP_DASHBOARD=ON \
    "${launcher[@]}" > "$b.configure.log" 2>&1
  c=$(date +%s.%N)
  cmake --build "$b" -j2 --target skysep > "$b.skysep.log" 2>&1
  k=$(date +%s.%N); r=$k
  if [ "${3:-}" = rest ]; then cmake --build "$b" -j2 > "$b.rest.log" 2>&1; r=$(date +%s.%N); fi
  printf '%s configure %.1f skysep %.1f rest %.1f\n' "$1" "$(echo "$c - $s" | bc)" \
    "$(echo "$k - $c" | bc)" "$(echo "$r - $k" | bc)" >> "$out"
  rm -rf "$b"
}
one after1 "$root" rest
one before1 "$src_before" rest
one after2 "$root"
one before2 "$src_before"
