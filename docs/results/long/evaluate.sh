#!/usr/bin/env bash
# The long runs' final policies on the held-out set every held-out table here uses (seed 1000,
# 500 scenarios, atcenv profile, deterministic: the mean action), against the tuned MVP
# (mvp:1800:1.1, docs/results/mvp-tuning/), the authors' MVP and no-drift; then the best
# 100-episode windows (the paper's Tables VI-VIII convention) and curves of every committed run.
# Writes heldout.txt, heldout_scenarios.csv (every scenario's measures: verify.sh recomputes the
# table from them), tables.md, report.md, curves.csv and figures here.
#   docs/results/long/evaluate.sh [RUNS_DIR=runs/long]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
here="$root/docs/results/long"
runs="${1:-runs/long}"
policies="mvp:1800:1.1,mvp,no-drift"
for r in "$runs"/*-s[0-9]*; do
  [ -f "$r/checkpoint.skyckpt" ] || continue
  want=$(grep -oP 'episodes: \K[0-9]+' "$r/config.txtpb" | head -1)
  have=$(( $(grep -c . "$r/episodes.csv") - 1 ))
  if [ "$have" -lt "$want" ]; then echo "evaluate: $(basename "$r") not finished ($have of $want episodes)"; continue; fi
  policies+=",$(basename "$r")=checkpoint:$r"
done
"$root/build/skysep" eval --profile atcenv --policy "$policies" --episodes 500 --seed 1000 \
  --deterministic --scenarios-csv "$here/heldout_scenarios.csv" --log-level warn > "$here/heldout.txt"
# From the repository root, so the report names its runs as verify.sh's report does.
(cd "$root" && build/skysep report docs/results/long/runs --out docs/results/long --log-level warn > /dev/null)
echo "evaluate: $policies -> $here"
