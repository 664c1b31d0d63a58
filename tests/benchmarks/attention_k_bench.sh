#!/usr/bin/env bash
# Actor inference at scale: a trained policy acting on N aircraft at the training density
# (10,000 km^2 per 20 aircraft), reading every other aircraft (k = 0) or only its k nearest
# (`--attention-k`). Agent-steps/s from `skysep eval --json`: simulator step, reward, the
# policy's input and one batched inference per step, one env, deterministic actions, each k on
# the same scenarios in this one script (compare the rows with each other, not across machines).
#   tests/benchmarks/attention_k_bench.sh [SKYSEP=build/skysep] [POLICY=the long run's
#       rel-transformer checkpoint] [N=1000] [EPISODES=1] [K...=0 16 64]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="${1:-$root/build/skysep}"
policy="${2:-$root/docs/results/long/runs/rel-transformer-s1/checkpoint.skyckpt}"
n="${3:-1000}"
episodes="${4:-1}"
shift $(( $# < 4 ? $# : 4 ))
ks=("$@")
(( ${#ks[@]} > 0 )) || ks=(0 16 64)
[[ -x "$bin" ]] || { echo "attention_k_bench: no skysep binary at $bin" >&2; exit 1; }
[[ -f "$policy" ]] || { echo "attention_k_bench: no checkpoint at $policy" >&2; exit 1; }
area=$(awk -v n="$n" 'BEGIN { printf "%.0f", 1e10 * n / 20 }')
echo "policy: $policy; $n aircraft in ${area} m^2; $episodes episode(s) each; $(grep -o -m1 'avx512_bf16' /proc/cpuinfo || echo 'no avx512_bf16')"
echo "k,agent_steps_per_s,ratio_to_first"
first=""
for k in "${ks[@]}"; do
  json="$("$bin" eval --policy "checkpoint:$policy" --deterministic --episodes "$episodes" \
    --aircraft "$n" --set env.airspace_area_m2="$area" --attention-k "$k" --json --log-level warn)"
  rate="$(printf '%s' "$json" | /usr/bin/python3 -c 'import json,sys; d=json.load(sys.stdin); d=d["policies"][0] if "policies" in d else d; print(d["agent_steps_per_s"])')"
  [[ -n "$first" ]] || first="$rate"
  awk -v k="$k" -v r="$rate" -v f="$first" 'BEGIN { printf "%s,%.0f,%.2f\n", k, r, r / f }'
done
