#!/usr/bin/env bash
# The evaluation of the attention variants and rel-gru (README.md), after
#   build/skysep experiment --config deploy/protocols/reduced.txtpb --out runs/variants \
#     --methods rel-transformer-additive,rel-transformer-decay,rel-gru --references mvp \
#     --seeds 1 --heldout-episodes 500
# (which writes the held-out comparison itself): copies each finished run's logs and actor into
# runs/ here, then sweeps the final actors and MVP zero-shot across traffic (trained at 20
# aircraft; 20 to 1,000 at the training density), reading every other aircraft (to 200) and
# their 16 nearest (to 1,000). Run from the repository root; SKYSEP names the binary (default build/skysep).
set -euo pipefail
src=${1:-runs/variants}
bin=${SKYSEP:-build/skysep}
dst=docs/results/variants
mkdir -p "$dst/runs"
policies=mvp
for m in rel-transformer-additive rel-transformer-decay rel-gru; do
  run="$src/$m-s1"
  [ -f "$run/actor.skyckpt" ] || continue
  mkdir -p "$dst/runs/$m-s1"
  cp "$run"/{episodes.csv,config.txtpb,metadata.json,learning_curves.png,actor.skyckpt} "$dst/runs/$m-s1/"
  policies+=",$m-s1=checkpoint:$dst/runs/$m-s1/actor.skyckpt"
done
[ -d "$src/mvp-s1" ] && mkdir -p "$dst/runs/mvp-s1" && cp "$src/mvp-s1"/* "$dst/runs/mvp-s1/"
[ -d "$src/heldout" ] && cp -r "$src/heldout" "$dst/runs/"
"$bin" report "$dst/runs" --out "$dst" --log-level warn > /dev/null
# Every other aircraft up to 200 (beyond, k = 0 costs O(N^2) per step); the 16 nearest to 1,000.
"$bin" sweep --policy "$policies" --aircraft 20,50,100,200 --episodes 20 --attention-k 0 \
  --out "$dst/sweep-k0" --log-level warn
"$bin" sweep --policy "$policies" --aircraft 20,50,100,200,500,1000 --episodes 20 --attention-k 16 \
  --out "$dst/sweep-k16" --log-level warn
