#!/usr/bin/env bash
# Transport throughput (issue #5): skysep's step-batch and weights messages between two
# processes on loopback, against ddsperf (cyclonedds-tools) between two processes with the same
# payload size, reliable keep-all, the same loopback configuration.
#   tests/benchmarks/transport_bench.sh [SECONDS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bench="$root/build/bench/transport_bench"
secs="${1:-5}"
[[ -x "$bench" ]] || { echo "build first: deploy/build.sh (benchmarks on)"; exit 2; }
command -v ddsperf > /dev/null || { echo "ddsperf missing: apt-get install cyclonedds-tools"; exit 2; }
export CYCLONEDDS_URI="file://$root/deploy/dds/loopback.xml"
domain=119
for kind in steps weights; do
  out="$(mktemp)"
  "$bench" sub --kind "$kind" --domain "$domain" --seconds "$secs" > "$out" &
  sub=$!
  size="$("$bench" pub --kind "$kind" --domain "$domain" --seconds "$((secs + 2))" | awk '/payload/ { print $2 }')"
  wait "$sub"
  ours="$(cat "$out")"; rm -f "$out"
  msgs="$(sed -E 's/.*: ([0-9]+) msg\/s.*/\1/' <<< "$ours")"
  echo "$ours"
  # ddsperf's KS topic: seq, key, octet sequence; size = the whole sample. Its subscriber takes
  # in a listener (on the receive thread) by default; skysep takes on a waitset, as ddsperf's
  # `sub waitset` does.
  for mode in listener waitset; do
    dout="$(mktemp)"
    ddsperf -i "$domain" -k all -D "$((secs + 3))" sub "$mode" > "$dout" 2>&1 &
    dsub=$!
    sleep 0.5
    ddsperf -i "$domain" -k all -D "$((secs + 1))" -Qminmatch:1 -Qinitwait:10 pub size "$size" > /dev/null 2>&1 || true
    wait "$dsub" || true
    # Per-second lines: "... rate X kS/s Y Mb/s ..."; the steady seconds (not the first, last).
    theirs="$(awk '/ size .* total .* rate / { for (i = 1; i <= NF; ++i) if ($i == "rate") { r[++n] = $(i+1) } }
                   END { s = 0; k = 0; for (i = 2; i < n; ++i) { s += r[i]; ++k } if (k) printf "%.0f", 1000 * s / k }' "$dout")"
    rm -f "$dout"
    echo "ddsperf ($mode) $kind-size ($size B) samples: ${theirs:-?} msg/s, $(awk -v m="${theirs:-0}" -v s="$size" 'BEGIN { printf "%.1f", m * s / 1e6 }') MB/s"
    awk -v a="$msgs" -v b="${theirs:-0}" -v k="$kind" -v m="$mode" 'BEGIN { if (b > 0) printf "ratio %s: skysep / ddsperf %s = %.2f\n", k, m, a / b }'
  done
done
