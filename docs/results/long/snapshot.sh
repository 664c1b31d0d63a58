#!/usr/bin/env bash
# Copies a long run's artefacts from its run directory into this folder, to be committed (at
# least every hour of training: a machine may not survive to the next session): runs/RUN once
# finished, running/RUN before.
#   docs/results/long/snapshot.sh [RUNS_DIR=runs/long] [RUN=rel-fnn-s1]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
runs="${1:-runs/long}"
run="${2:-rel-fnn-s1}"
src="$runs/$run"
[ -f "$src/checkpoint.skyckpt" ] || { echo "snapshot: no checkpoint in $src" >&2; exit 1; }
# A finished run goes to runs/ (what the report and verify.sh read), one still training to
# running/ (so the committed tables stay those of finished runs).
want=$(grep -oP 'episodes: \K[0-9]+' "$src/config.txtpb" | head -1)
have=$(( $(grep -c . "$src/episodes.csv") - 1 ))
dst="$here/running/$run"
if [ "$have" -ge "$want" ]; then dst="$here/runs/$run"; rm -rf "$here/running/$run"; fi
mkdir -p "$dst"
for f in checkpoint.skyckpt actor.skyckpt metadata.json episodes.csv events.csv config.txtpb learning_curves.png; do
  [ -f "$src/$f" ] && cp "$src/$f" "$dst/$f"
done
# The actors kept every run.keep_actor_every_episodes (seeds 2 and 3): the validation choice.
if [ -d "$src/actors" ]; then mkdir -p "$dst/actors" && cp "$src"/actors/*.skyckpt "$dst/actors/"; fi
echo "snapshot: $run at $have of $want episodes -> $dst"
