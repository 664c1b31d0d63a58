#!/usr/bin/env bash
# The cross-check of docs/results/bluesky/README.md, from a build: 100 scenarios of the held-out
# seed exported to BlueSky, flown in skysep and in headless BlueSky, then paired.
#   docs/results/bluesky/run.sh [BUILD_DIR] [EPISODES]     (about 50 min: BlueSky, 9 s a scenario)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
episodes="${2:-100}"
skysep="$build/skysep"
py=/usr/bin/python3
policy="$root/docs/results/variants/runs/rel-fnn-s1/actor.skyckpt"   # paper profile, 1,000 episodes
bank="$here/bank25/rel-fnn-bank25-s1/actor.skyckpt"   # the same, trained with env.max_bank_deg=25
pp="$(bash "$root/../shared/thirdparty/setup.sh" "$build/thirdparty" 2> "$build/thirdparty-setup.log" | tail -1)"
export PYTHONPATH="$pp:$build/python" BLUESKY_WORKDIR="$build/thirdparty/bluesky-work"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$skysep" scenarios export --seed 1000 --episodes "$episodes" --out "$work/scn"
(cd "$work/scn" && sha256sum scenario-*.scn) > "$here/scenarios.sha256"
policies="no-drift,mvp:bluesky,rel-fnn-s1=checkpoint:$policy,rel-fnn-bank25-s1=checkpoint:$bank"
"$skysep" eval --scenarios "$work/scn" --deterministic --scenarios-csv "$here/skysep_rows.csv" \
  --policy "$policies" > "$here/skysep_eval.txt"
"$skysep" eval --scenarios "$work/scn" --deterministic --set env.max_bank_deg=25 \
  --scenarios-csv "$here/skysep_bank25_rows.csv" --policy "$policies" > "$here/skysep_bank25_eval.txt"
fly="$root/integrations/bluesky/fly.py"
nice "$py" "$fly" "$work/scn" --reso OFF --out "$here/bluesky_off.csv"
nice "$py" "$fly" "$work/scn" --reso MVP --out "$here/bluesky_mvp.csv"
nice "$py" "$fly" "$work/scn" --reso OFF --policy "$policy" --label bluesky-skysep:rel-fnn-s1 \
  --out "$here/bluesky_rel_fnn.csv"
nice "$py" "$fly" "$work/scn" --reso OFF --policy "$bank" --label bluesky-skysep:rel-fnn-bank25-s1 \
  --out "$here/bluesky_rel_fnn_bank25.csv"
nice "$py" "$fly" "$work/scn" --reso MVP --mvp-speed-cap 200,250 --label bluesky-mvp-capped-200-250 \
  --out "$here/bluesky_mvp_cap.csv"
"$py" "$here/make_table.py" "$here" > "$here/table.md"
cat "$here/table.md"
