#!/usr/bin/env bash
# The heap setting of common/allocator.cc against jemalloc's default extent fit (2^6): the
# learner's memory growth over 100 relative-transformer updates (tests/learner/
# learner_memory_test.cc) and the SAC update times (build/bench/sac_bench), each pair run back
# to back. Usage: tests/benchmarks/allocator_bench.sh [ROUNDS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
rounds="${1:-2}"
declare -A confs=([skysep]="" [default-fit]="lg_extent_max_active_fit:6")
for r in $(seq 1 "$rounds"); do
  for name in skysep default-fit; do
    echo "== round $r, heap: $name (MALLOC_CONF='${confs[$name]}')"
    MALLOC_CONF="${confs[$name]}" "$root/build/tests/learner/learner_test" \
      --gtest_filter='LearnerMemoryTest.*' 2>&1 | grep -E "resident set:|OK \]|FAILED \]" |
      sed 's/^/  /' || true
    MALLOC_CONF="${confs[$name]}" "$root/build/bench/sac_bench" \
      --benchmark_filter='BM_SacUpdate/(1|3)/0/1/0/|BM_SacUpdate/1/1/1/0/' 2>&1 | grep BM_ |
      awk '{print "  " $NF " " $(NF-1) ": " $2 " " $3}'
  done
done
