#!/usr/bin/env bash
# The evaluation of the 3-seed reduced experiment's final policies (README.md): the traffic
# sweep of every seed-SEED method against MVP and no-drift, and trajectory pictures of one
# held-out scenario. Needs the checkpoints in runs/reduced3 (not committed: 3 MB each). Run from
# the repository root after `skysep experiment ... --out runs/reduced3` (which writes the
# held-out comparison itself).
set -euo pipefail
src=${1:-runs/reduced3}
seed=${2:-1}
dst=docs/results/reduced-3seeds
policies=mvp,no-drift
for m in abs-fnn rel-fnn abs-transformer rel-transformer; do
  [ -f "$src/$m-s$seed/checkpoint.skyckpt" ] && policies+=",$m-s$seed=checkpoint:$src/$m-s$seed"
done
build/skysep sweep --policy "$policies" --aircraft 10,20,40 --density 0.5,1,2 --episodes 200 \
  --seed 1000 --deterministic --out "$dst/sweep"
for p in mvp no-drift "rel-fnn-s$seed=checkpoint:$src/rel-fnn-s$seed" "rel-transformer-s$seed=checkpoint:$src/rel-transformer-s$seed"; do
  name=${p%%=*}
  [[ $p == *checkpoint:* && ! -f ${p#*checkpoint:}/checkpoint.skyckpt ]] && continue
  build/skysep render --seed 1000 --steps 150 --policy "$p" --deterministic --out "$dst/scenario-1000-$name.png" --log-level warn
done
