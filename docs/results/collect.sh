#!/usr/bin/env bash
# Copies the finished runs of an experiment directory (default: the 3-seed reduced experiment,
# runs/reduced3, see README.md) into DST/runs/ (per-episode logs and configs; checkpoints stay in
# the experiment directory), with the held-out comparison, then regenerates DST's report. Run
# from the repository root:
#   bash docs/results/collect.sh [EXPERIMENT_DIR [DST]]
set -euo pipefail
src=${1:-runs/reduced3}
dst=${2:-docs/results/reduced-3seeds}
mkdir -p "$dst/runs"
for r in "$src"/*-s[0-9]*; do
  [ -f "$r/episodes.csv" ] || continue
  want=$(grep -oP 'episodes: \K[0-9]+' "$r/config.txtpb" | head -1)
  have=$(( $(grep -c . "$r/episodes.csv") - 1 ))
  if [ "$have" -lt "$want" ]; then echo "skip $(basename "$r"): $have of $want episodes"; continue; fi
  d="$dst/runs/$(basename "$r")"; mkdir -p "$d"
  cp "$r/episodes.csv" "$r/config.txtpb" "$d/"
  cp "$r/reference_policy.txt" "$d/" 2>/dev/null || true
done
# The committed held-out table may merge evaluations of several sessions (runs/heldout/heldout.md
# says which): one with fewer policies is not copied over it.
policies() { [ -f "$1" ] && cut -d, -f1 "$1" | sort -u | grep -vc '^policy$' || echo 0; }
if [ -d "$src/heldout" ]; then
  if [ "$(policies "$src/heldout/heldout.csv")" -lt "$(policies "$dst/runs/heldout/heldout.csv")" ]; then
    echo "not copied: $src/heldout has fewer policies than $dst/runs/heldout (merge by hand)"
  else
    mkdir -p "$dst/runs/heldout"; cp "$src"/heldout/heldout.{md,json,csv} "$dst/runs/heldout/"
    cp "$src/heldout/heldout_scenarios.csv" "$dst/runs/heldout/" 2>/dev/null || true
  fi
fi
build/skysep report "$dst/runs" --out "$dst" --log-level warn > /dev/null
echo "collected into $dst"
