#!/usr/bin/env bash
# Held-out evaluation of every committed seed of the variants (README.md, "Every seed, held
# out"): the authors' MVP, the tuned one (mvp:3600:1.15, mvp-tuning/) and each run's final
# actor, deterministic, on the held-out set of reduced-3seeds/
# (seed 1000, 500 scenarios, paper profile), into runs/heldout-seeds/ (heldout.txt, the table;
# heldout_scenarios.csv, the rows verify.sh recomputes it from), then the report's tables.
# Run from the repository root; SKYSEP names the binary (default build/skysep).
set -euo pipefail
root=$(pwd)
bin=$(realpath "${SKYSEP:-build/skysep}")
runs=$root/docs/results/variants/runs
dst=$runs/heldout-seeds
mkdir -p "$dst"
policies=mvp,mvp:3600:1.15
for m in rel-fnn rel-transformer-additive rel-transformer-decay rel-gru; do
  for s in 1 2 3; do
    run=$runs/$m-s$s
    [ -f "$run/actor.skyckpt" ] && policies+=",$m-s$s=checkpoint:$run/actor.skyckpt"
  done
done
(cd "$dst" && "$bin" eval --profile paper --episodes 500 --seed 1000 --deterministic \
  --policy "$policies" --scenarios-csv heldout_scenarios.csv --log-level warn > heldout.txt)
"$bin" report docs/results/variants/runs --out docs/results/variants --log-level warn > /dev/null
