#!/usr/bin/env bash
# Sets skysep up on a fresh Debian 12 machine and runs the main job: a short single-process
# training of the relative-state FNN (paper profile, 20 aircraft), then an evaluation of the
# trained policy against the MVP and no-drift references on the same scenarios. On 2 cores, from
# a fresh clone: ~5 minutes compiling, 2 (bf16) to 6 (fp32) training. Works from any directory;
# extra arguments go to `skysep train`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/install-deps.sh"
SKYSEP_TARGET=skysep "$root/deploy/build.sh"  # only what it runs; deploy/test.sh builds the rest
skysep="$root/build/skysep"
out="$root/runs"
run="quickstart-$(date +%Y%m%d-%H%M%S)"
"$skysep" --version
echo
echo "quickstart: training rel-fnn for 200 episodes into $out/$run (Ctrl-C stops cleanly)"
"$skysep" train --transport inproc --run-id "$run" --episodes 200 --architecture rel-fnn \
  --set run.out_dir="$out" --set learner.batch_mode=agent_rows \
  --set replay.min_size_transitions=8192 "$@"
echo
echo "quickstart: the trained policy, the tuned MVP, the authors' MVP and no-drift on the same 100 new scenarios (seed 7):"
"$skysep" eval --policy "checkpoint:$out/$run,mvp:3600:1.15,mvp,no-drift" --episodes 100 --seed 7 | tee "$out/$run/eval.txt"
"$skysep" render --seed 1 --out "$out/$run/scenario-seed1.png"
echo "quickstart: outputs in $out/$run (episodes.csv, checkpoint, evaluations, a scenario picture)"
