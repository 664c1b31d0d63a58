#!/usr/bin/env bash
# The batch-unit ablation (issue #24, README.md here): both arms' final policies on the held-out
# set every held-out table here uses (seed 1000, 500 scenarios, atcenv profile, deterministic)
# against the tuned MVP (mvp:1800:1.1, docs/results/mvp-tuning/), the authors' MVP and no-drift;
# then each arm's best 100-episode windows and curves, and the overlay of the two arms.
# Writes heldout.txt, heldout_scenarios.csv (verify.sh recomputes the table from them),
# {joint-steps,agent-rows}/{tables.md,report.md,curves.csv,fig*.png} and overlay.png here.
#   docs/results/batch-unit/evaluate.sh [RUNS_DIR=runs/batch-unit]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
here="$root/docs/results/batch-unit"
runs="${1:-runs/batch-unit}"
policies="mvp:1800:1.1,mvp,no-drift"
for arm in joint-steps agent-rows; do
  r="$runs/$arm/rel-fnn-s1"
  want=$(grep -oP 'episodes: \K[0-9]+' "$r/config.txtpb" | head -1)
  have=$(( $(grep -c . "$r/episodes.csv") - 1 ))
  if [ "$have" -lt "$want" ]; then echo "evaluate: $arm not finished ($have of $want episodes)" >&2; exit 1; fi
  d="$here/$arm/runs/rel-fnn-s1"
  mkdir -p "$d"
  cp "$r"/{episodes.csv,config.txtpb,metadata.json,actor.skyckpt,checkpoint.skyckpt} "$d/"
  cp "$r/events.csv" "$d/" 2>/dev/null || true
  policies+=",$arm=checkpoint:$d"
  (cd "$root" && build/skysep report "docs/results/batch-unit/$arm/runs" --out "docs/results/batch-unit/$arm" \
    --log-level warn > /dev/null)
done
"$root/build/skysep" eval --profile atcenv --policy "$policies" --episodes 500 --seed 1000 \
  --deterministic --scenarios-csv "$here/heldout_scenarios.csv" --log-level warn > "$here/heldout.txt"
/usr/bin/python3 "$here/overlay.py"
echo "evaluate: $policies -> $here"
