#!/usr/bin/env bash
# Resumes a long run in the background (niced), logging to RUNS_DIR.log. On a machine that
# still has the run directory, it goes on from that (its checkpoint and replay table). On a new
# one, it first copies the artefacts committed here into RUNS_DIR/RUN; without the replay table
# (not committed: over 1 GB) the run then refills it to replay.min_size_transitions before the
# learner updates again (docs/learner.md), and events.csv and learning_curves.png mark that.
#   docs/results/long/resume.sh [RUNS_DIR=runs/long] [RUN=rel-fnn-s1] [METHOD=rel-fnn]
# SKYSEP_BIN names the binary (default build/skysep): a copy of it keeps a run on one build while
# build/ is rebuilt; SKYSEP_NICE its niceness (default 10). The seed is the run's -sN.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
here="$root/docs/results/long"
runs="${1:-runs/long}"
run="${2:-rel-fnn-s1}"
method="${3:-rel-fnn}"
table="$runs/$run/replay_table.skyrt"
if [ -f "$runs/$run/checkpoint.skyckpt" ]; then
  echo "resume: $runs/$run exists here; going on from it"
  # A run killed without a clean stop leaves a table older than its last checkpoint, which a
  # resume refuses: set it aside, so the table refills.
  if [ -f "$table" ] && [ "$table" -ot "$runs/$run/checkpoint.skyckpt" ]; then
    mv "$table" "$table.older"
    echo "resume: $table was older than the checkpoint (not a clean stop): set aside, the table refills"
  fi
else
  mkdir -p "$runs/$run"
  snap="$here/running/$run"
  [ -d "$snap" ] || snap="$here/runs/$run"
  for f in checkpoint.skyckpt episodes.csv config.txtpb; do cp "$snap/$f" "$runs/$run/$f"; done
  [ -f "$snap/events.csv" ] && cp "$snap/events.csv" "$runs/$run/events.csv"
  if [ -d "$snap/actors" ]; then mkdir -p "$runs/$run/actors" && cp "$snap"/actors/* "$runs/$run/actors/"; fi
  echo "resume: copied the committed snapshot of $run into $runs/$run (the replay table refills)"
fi
bin="${SKYSEP_BIN:-$root/build/skysep}"
seed="${run##*-s}"  # rel-fnn-s2 -> 2
nohup nice -n "${SKYSEP_NICE:-10}" "$bin" experiment --config "$root/deploy/protocols/long.txtpb" \
  --methods "$method" --seeds "$seed" --references "" --heldout-episodes 0 --out "$runs" \
  >> "$runs.log" 2>&1 &
echo "resume: $run from episode $(tail -n 1 "$runs/$run/episodes.csv" | cut -d, -f1); log: $runs.log"
