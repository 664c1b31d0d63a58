#!/usr/bin/env bash
# The zero-shot sweep of every committed seed of the variants (README.md, "Every seed across
# traffic"), with MVP and the relative FNN (retrained as their baseline): each run's final actor,
# trained at 20 aircraft, flown at N aircraft at the training density (20 scenarios per N, seed
# 1, sampling as in training) as evaluate.sh sweeps seed 1: every other aircraft read to N = 200
# (sweep-seeds-k0/), the 16 nearest to N = 1,000 (sweep-seeds-k16/). Seed 1's rows of the
# variants and MVP repeat those of sweep-k0/ and sweep-k16/.
# Run from the repository root; SKYSEP names the binary (default build/skysep).
set -euo pipefail
bin=${SKYSEP:-build/skysep}
dst=docs/results/variants
policies=mvp
for m in rel-fnn rel-transformer-additive rel-transformer-decay rel-gru; do
  for s in 1 2 3; do
    run=$dst/runs/$m-s$s
    [ -f "$run/actor.skyckpt" ] && policies+=",$m-s$s=checkpoint:$run/actor.skyckpt"
  done
done
"$bin" sweep --policy "$policies" --aircraft 20,50,100,200 --episodes 20 --attention-k 0 \
  --out "$dst/sweep-seeds-k0" --log-level warn
"$bin" sweep --policy "$policies" --aircraft 20,50,100,200,500,1000 --episodes 20 --attention-k 16 \
  --out "$dst/sweep-seeds-k16" --log-level warn
