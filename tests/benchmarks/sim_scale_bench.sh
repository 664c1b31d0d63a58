#!/usr/bin/env bash
# The simulator from N = 20 to 1,000 (issue #29), and at N = 20 against a baseline build.
# Runs build/bench/sim_bench's step benchmarks (auto index, all pairs and grid: the second
# argument, tests/benchmarks/sim_bench.cc), then, when BASELINE names another sim_bench binary
# (one built before the grid, or before a change: its step rows named /20 or /20/0), the N = 20
# rows of both alternately, ROUNDS times, so the two are compared under the same load. Prints medians of CPU time per step (the machine may be
# shared; wall time then counts others' work).
#   tests/benchmarks/sim_scale_bench.sh [BASELINE_SIM_BENCH] [ROUNDS=3]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
new="$root/build/bench/sim_bench"
base="${1:-}"
rounds="${2:-3}"
grep -q avx512_bf16 /proc/cpuinfo && echo "cpu: avx512_bf16" || echo "cpu: no avx512_bf16"
echo "== step benchmarks, N = 10 to 1,000 (second argument: 0 auto, 1 all pairs, 2 grid)"
"$new" --benchmark_filter='BM_Step(WithReward|RewardSafety|RewardRelObs)/' --benchmark_time_unit=ns \
  --benchmark_repetitions="$rounds" --benchmark_report_aggregates_only=true --benchmark_format=csv 2>/dev/null |
  awk -F, '/_median/ {gsub(/"/, "", $1); printf "  %s: %.0f ns/step, %.3g agent-steps/s\n", $1, $4, $NF}'
[[ -n "$base" ]] || exit 0
echo "== N = 20: this build against $base, alternately, $rounds rounds"
for r in $(seq 1 "$rounds"); do
  for which in baseline new; do
    if [[ "$which" == baseline ]]; then
      "$base" --benchmark_filter='BM_Step(WithReward|RewardSafety|RewardRelObs)/20(/0)?$|BM_EnvLoopRelObs/20$|BM_ObservationManyScenes<.*>/20$' \
        --benchmark_time_unit=ns --benchmark_format=csv 2>/dev/null
    else
      "$new" --benchmark_filter='BM_Step(WithReward|RewardSafety|RewardRelObs)/20/0$|BM_EnvLoopRelObs/20$|BM_ObservationManyScenes<.*>/20$' \
        --benchmark_time_unit=ns --benchmark_format=csv 2>/dev/null
    fi | awk -F, -v w="$which" '/^"BM_/ {n = $1; gsub(/"/, "", n); sub(/\/20(\/0)?$/, "", n); print w, n, $4}'
  done
done | /usr/bin/python3 -c '
import sys, statistics, collections
t = collections.defaultdict(list)
for line in sys.stdin:
    w, name, ns = line.split()
    t[(name, w)].append(float(ns))
for name in sorted({n for n, _ in t}):
    b, n = statistics.median(t[(name, "baseline")]), statistics.median(t[(name, "new")])
    print(f"  {name}: baseline {b:.0f} ns, this build {n:.0f} ns ({n / b - 1:+.1%})")
'
