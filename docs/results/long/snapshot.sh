#!/usr/bin/env bash
# Copies a long run's artefacts from its run directory into this folder, to be committed (at
# least every hour of training: a machine may not survive to the next session).
#   docs/results/long/snapshot.sh [RUNS_DIR=runs/long] [RUN=rel-fnn-s1]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
runs="${1:-runs/long}"
run="${2:-rel-fnn-s1}"
src="$runs/$run"
[ -f "$src/checkpoint.skyckpt" ] || { echo "snapshot: no checkpoint in $src" >&2; exit 1; }
mkdir -p "$here/runs/$run"
for f in checkpoint.skyckpt actor.skyckpt metadata.json episodes.csv events.csv config.txtpb learning_curves.png; do
  [ -f "$src/$f" ] && cp "$src/$f" "$here/runs/$run/$f"
done
echo "snapshot: $run at $(tail -n 1 "$src/episodes.csv" | cut -d, -f1) episodes -> $here/runs/$run"
