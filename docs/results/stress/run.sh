#!/usr/bin/env bash
# The robustness table of issue #43 (README.md here): `skysep stress`'s whole suite on the
# held-out scenarios (seed 1000, 100 per condition, N = 20), every policy acting
# deterministically, paired against the MVP tuned on the validation set for that profile
# (docs/results/mvp-tuning/). Run from the repository root; SKYSEP names the binary.
#   docs/results/stress/run.sh [paper|atcenv|both]
set -euo pipefail
bin=${SKYSEP:-build/skysep}
here=docs/results/stress
which=${1:-both}
v=docs/results/variants/runs
l=docs/results/long/runs
if [ "$which" = paper ] || [ "$which" = both ]; then
  "$bin" stress --profile paper --seed 1000 --episodes 100 --deterministic --conditions all \
    --policy "mvp:3600:1.15,mvp,mvp:bluesky,rel-fnn-s1=checkpoint:$v/rel-fnn-s1/actor.skyckpt,rel-gru-s1=checkpoint:$v/rel-gru-s1/actor.skyckpt,rel-transformer-additive-s1=checkpoint:$v/rel-transformer-additive-s1/actor.skyckpt" \
    --out "$here/paper" --log-level warn > /dev/null
fi
if [ "$which" = atcenv ] || [ "$which" = both ]; then
  "$bin" stress --profile atcenv --seed 1000 --episodes 100 --deterministic --conditions all \
    --policy "mvp:1800:1.1,mvp,rel-fnn-long-s1=checkpoint:$l/rel-fnn-s1/actor.skyckpt,rel-transformer-long-s1=checkpoint:$l/rel-transformer-s1/actor.skyckpt" \
    --out "$here/atcenv" --log-level warn > /dev/null
fi
