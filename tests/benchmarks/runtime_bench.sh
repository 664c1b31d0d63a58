#!/usr/bin/env bash
# End-to-end runtime figures (issue #5), each a real `skysep train --transport dds` run on this
# machine watched by `skysep monitor --csv`:
#   1. agent transitions/s reaching the replay with 1 and 2 actor processes, unthrottled
#      (replay.samples_per_insert=0) and the learner idle (min size never reached), so only
#      actors -> DDS -> replay is measured; default env (20 aircraft, 4 envs per actor);
#   2. the learner's time waiting for data under the paper's ratio (one batch per 8 env steps)
#      with agent-row batches of 2048, 1 actor;
#   3. run 1 with 1 actor again with transport.security=off, for the cost of DDS Security
#      (every run above uses the default, signed messages).
#   tests/benchmarks/runtime_bench.sh [SECONDS]
# SKYSEP_BIN names another skysep binary (an older build, for a before/after comparison).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="${SKYSEP_BIN:-$root/build/skysep}"
secs="${1:-40}"
work="$(mktemp -d /tmp/skysep_runtime_bench.XXXXXX)"
trap 'rm -rf "$work"' EXIT
domain=117

run() {  # NAME SECONDS ARGS...
  local name="$1" t="$2"; shift 2
  # The monitor watches this run with its credentials (made by whichever process comes first).
  local sec=(); for a in "$@"; do [[ $a == transport.security=* ]] && sec=(--set "$a"); done
  "$bin" monitor --run "$name" --set transport.domain_id=$domain --set run.out_dir="$work/out" \
    "${sec[@]}" --interval 1 --duration "$((t + 5))" --csv "$work/$name.csv" > /dev/null 2>&1 &
  local mon=$!
  setsid "$bin" train --transport dds --run-id "$name" --episodes 100000 --log-level warn \
    --set transport.domain_id=$domain --set run.out_dir="$work/out" "$@" > "$work/$name.log" 2>&1 &
  local pid=$!
  sleep "$t"
  kill -INT -- "-$pid" 2>/dev/null || true
  wait "$pid" || true
  kill "$mon" 2>/dev/null || true
  wait "$mon" 2>/dev/null || true
}

# Rate of column COL between the first row at or after 10 s and the last row (a slope).
slope() {
  awk -F, -v col="$2" 'NR > 1 && $1 >= 10 { if (!t0) { t0 = $1; v0 = $col } t1 = $1; v1 = $col }
                       END { if (t1 > t0) printf "%.0f", (v1 - v0) / (t1 - t0); else print "?" }' "$1"
}
mean_after() {
  awk -F, -v col="$2" 'NR > 1 && $1 >= 15 { s += $col; ++n } END { if (n) printf "%.4f", s / n; else print "?" }' "$1"
}

for k in 1 2; do
  run "unthrottled-$k" "$secs" --actors "$k" --set replay.samples_per_insert=0 \
    --set replay.min_size_transitions=20000000
  echo "actors=$k unthrottled: $(slope "$work/unthrottled-$k.csv" 8) agent transitions/s reach the replay"
done
run paper-ratio "$((secs + 20))" --actors 1 --set learner.batch_mode=agent_rows
echo "paper ratio, 1 actor, agent-row batches of 2048: learner waiting $(mean_after "$work/paper-ratio.csv" 17) of its time," \
     "$(mean_after "$work/paper-ratio.csv" 13) updates/s, replay in $(slope "$work/paper-ratio.csv" 8) transitions/s"
run unthrottled-off "$secs" --actors 1 --set replay.samples_per_insert=0 \
  --set replay.min_size_transitions=20000000 --set transport.security=off
echo "actors=1 unthrottled, transport.security=off: $(slope "$work/unthrottled-off.csv" 8) agent transitions/s reach the replay"
