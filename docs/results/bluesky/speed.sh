#!/usr/bin/env bash
# Wall time of the same MVP evaluation in skysep and in headless BlueSky, on this machine:
# `skysep eval --scenarios` (mvp:bluesky) of 1,000 exported held-out scenarios, and fly.py with
# BlueSky's RESO MVP on the first N of them (default 50; BlueSky takes about 6.5 s a scenario).
#   docs/results/bluesky/speed.sh [BUILD_DIR] [N] > docs/results/bluesky/speed.txt
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
n="${2:-50}"
pp="$(bash "$root/../shared/thirdparty/setup.sh" "$build/thirdparty" 2> "$build/thirdparty-setup.log" | tail -1)"
export PYTHONPATH="$pp:$build/python" BLUESKY_WORKDIR="$build/thirdparty/bluesky-work"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores," \
  "$(grep -q avx512_bf16 /proc/cpuinfo && echo with || echo without) avx512_bf16; $(date -u +%F)"
"$build/skysep" scenarios export --seed 1000 --episodes 1000 --out "$work/scn" --log-level warn
mkdir "$work/first"
for f in $(ls "$work/scn"/scenario-*.scn | head -n "$n"); do ln -s "$f" "$work/first/"; done
t0=$(date +%s.%N)
"$build/skysep" eval --scenarios "$work/scn" --policy mvp:bluesky --log-level warn > "$work/eval.txt"
t1=$(date +%s.%N)
"$build/skysep" eval --scenarios "$work/first" --policy mvp:bluesky --log-level warn > /dev/null
t2=$(date +%s.%N)
/usr/bin/python3 "$root/integrations/bluesky/fly.py" "$work/first" --reso MVP --out "$work/bs.csv" > "$work/fly.log" 2>&1
t3=$(date +%s.%N)
/usr/bin/python3 - "$t0" "$t1" "$t2" "$t3" "$n" <<'PY'
import sys
t0, t1, t2, t3, n = (float(v) for v in sys.argv[1:])
sk, skn, bs = t1 - t0, t2 - t1, t3 - t2
print(f"skysep eval, 1,000 scenarios (mvp:bluesky, one process, start-up included): {sk:.2f} s")
print(f"skysep eval, the first {n:.0f}: {skn:.2f} s")
print(f"BlueSky RESO MVP (fly.py, headless, one process), the first {n:.0f}: {bs:.1f} s, "
      f"{bs / n:.2f} s a scenario")
print(f"BlueSky for 1,000 at that rate: {bs / n * 1000:.0f} s; skysep is {bs / n * 1000 / sk:.0f}x "
      "faster")
PY
