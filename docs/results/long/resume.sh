#!/usr/bin/env bash
# Resumes a long run on any machine from the artefacts committed here: copies them into
# RUNS_DIR/RUN and starts the experiment again in the background (niced), logging to
# RUNS_DIR.log. Without the replay table (not committed: over 1 GB), the resumed run refills it
# to replay.min_size_transitions before updating again (docs/learner.md).
#   docs/results/long/resume.sh [RUNS_DIR=runs/long] [RUN=rel-fnn-s1] [METHOD=rel-fnn]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
here="$root/docs/results/long"
runs="${1:-runs/long}"
run="${2:-rel-fnn-s1}"
method="${3:-rel-fnn}"
mkdir -p "$runs/$run"
for f in checkpoint.skyckpt episodes.csv config.txtpb; do cp "$here/$run/$f" "$runs/$run/$f"; done
nohup nice -n 10 "$root/build/skysep" experiment --config "$root/deploy/protocols/long.txtpb" \
  --methods "$method" --references "" --heldout-episodes 0 --out "$runs" >> "$runs.log" 2>&1 &
echo "resume: $run from $(tail -n 1 "$runs/$run/episodes.csv" | cut -d, -f1) episodes; log: $runs.log"
