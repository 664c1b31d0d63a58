#!/usr/bin/env bash
# The robustness table of issue #43 (README.md here): `skysep stress`'s whole suite on the
# held-out scenarios (seed 1000, 100 per condition, N = 20), every policy acting
# deterministically, paired against the MVP tuned on the validation set for that profile
# (docs/results/mvp-tuning/). Run from the repository root; SKYSEP names the binary.
#   docs/results/stress/run.sh [paper|atcenv|shield|both]  (both = paper and atcenv)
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
  # 4x the density does not fit the atcenv profile's spawn rule (20 aircraft 10 km apart in
  # 2,500 km^2): 3x instead.
  "$bin" stress --profile atcenv --seed 1000 --episodes 100 --deterministic \
    --conditions nominal,noise:0.05,noise:0.1,noise:0.2,delay:1,delay:2,noncoop:0.1,noncoop:0.3,super:8,super:16,super:32,super:64,density:2,density:3 \
    --policy "mvp:1800:1.1,mvp,rel-fnn-long-s1=checkpoint:$l/rel-fnn-s1/actor.skyckpt,rel-transformer-long-s1=checkpoint:$l/rel-transformer-s1/actor.skyckpt" \
    --out "$here/atcenv" --log-level warn > /dev/null
fi
if [ "$which" = shield ]; then
  # The shield (#44) around the relative FNN: MVP's resolution for every aircraft heading for a
  # loss of separation within 120 s (the default) or 300 s.
  f=$v/rel-fnn-s1/actor.skyckpt
  "$bin" stress --profile paper --seed 1000 --episodes 100 --deterministic --conditions all \
    --policy "mvp:3600:1.15,rel-fnn-s1=checkpoint:$f,rel-fnn-s1+shield120=shield:checkpoint:$f,rel-fnn-s1+shield300=shield:checkpoint:$f:300" \
    --out "$here/shield" --log-level warn > /dev/null
fi
