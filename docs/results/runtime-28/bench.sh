#!/usr/bin/env bash
# Issue #28, before and after back to back on one machine: BEFORE is a skysep binary built from
# 97d04fc (the tree before the runtime/ work), AFTER this tree's build/skysep. Two rounds of
# opposite order; each runs a 40-episode single-process training (wall time) and
# tests/benchmarks/runtime_bench.sh 30 (the same script for both binaries, via SKYSEP_BIN).
#   docs/results/runtime-28/bench.sh BEFORE_BIN OUT_DIR
set -u
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
before="$1"; out="$2"; mkdir -p "$out"
after="$root/build/skysep"
one() {  # ROUND NAME BIN
  local dir="$out/round$1"; mkdir -p "$dir"
  rm -rf "/tmp/ib_$2"
  /usr/bin/time -f "%e s wall" "$3" train --transport inproc --run-id ib --episodes 40 \
    --architecture rel-fnn --set run.out_dir="/tmp/ib_$2" --set learner.batch_mode=agent_rows \
    --set replay.min_size_transitions=8192 --log-level warn > "$dir/inproc_$2.txt" 2>&1
  tail -n 3 "/tmp/ib_$2/ib/episodes.csv" >> "$dir/inproc_$2.txt"
  SKYSEP_BIN="$3" bash "$root/tests/benchmarks/runtime_bench.sh" 30 > "$dir/runtime_$2.txt" 2>&1
}
one 1 after "$after"; one 1 before "$before"
one 2 before "$before"; one 2 after "$after"
echo finished > "$out/done"
