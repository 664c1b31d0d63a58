#!/usr/bin/env bash
# The throughput cost of DDS Security (issue #12): skysep's step-batch and weights messages
# between two processes on loopback, without security and with each protection setting
# (authenticate, sign, encrypt), run back to back in this script; each ratio is against the
# run without security.
#   tests/benchmarks/security_bench.sh [SECONDS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bench="$root/build/bench/transport_bench"
secs="${1:-5}"
[[ -x "$bench" ]] || { echo "build first: deploy/build.sh (benchmarks on)"; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
domain=118
run() {  # run KIND [SECURITY_DIR] -> msg/s
  local sec=() out
  [ -n "${2:-}" ] && sec=(--security "$2")
  out="$(mktemp)"
  "$bench" sub --kind "$1" --domain "$domain" --seconds "$secs" "${sec[@]}" > "$out" &
  local sub=$!
  "$bench" pub --kind "$1" --domain "$domain" --seconds "$((secs + 3))" "${sec[@]}" > /dev/null
  wait "$sub"
  sed -E 's/.*: ([0-9]+) msg\/s, ([0-9.]+) MB\/s.*/\1 \2/' "$out"
  rm -f "$out"
}
for p in none sign encrypt; do
  bash "$root/deploy/security/make-credentials.sh" "$work/$p" --domain "$domain" --partition bench --protection "$p"
done
for kind in steps weights; do
  read -r base base_mb <<< "$(run "$kind")"
  echo "$kind, no security: $base msg/s ($base_mb MB/s)"
  for p in none sign encrypt; do
    read -r m mb <<< "$(run "$kind" "$work/$p")"
    name=$p; [ "$p" = none ] && name=authenticate
    awk -v k="$kind" -v n="$name" -v m="$m" -v mb="$mb" -v b="$base" \
      'BEGIN { printf "%s, security %s: %s msg/s (%s MB/s), %.2f of no security\n", k, n, m, mb, m / b }'
  done
done
