#!/usr/bin/env bash
# Issue #43: MVP tuned per traffic level on the validation set (seed 2000), then the
# safety-efficiency frontier on the held-out set (seed 1000), paper profile, at the training
# density (20 aircraft per 10,000 km^2). Run from the repository root; SKYSEP names the binary.
#   docs/results/frontier/run.sh [tune|frontier|both]
set -euo pipefail
bin=${SKYSEP:-build/skysep}
here=docs/results/frontier
v=docs/results/variants/runs
which=${1:-both}
if [ "$which" = tune ] || [ "$which" = both ]; then
  # N = 20: the full default grid on 200 scenarios (docs/results/mvp-tuning/paper's set).
  "$bin" tune-mvp --profile paper --aircraft 20 --episodes 200 --out "$here/tune-n20" \
    --log-level warn > /dev/null
  # Larger N: a coarser grid and fewer scenarios (the grid at 1,000 aircraft costs ~6 s per
  # scenario and candidate on this machine).
  "$bin" tune-mvp --profile paper --aircraft 100,1000 --episodes 30,5 \
    --lookahead 300,600,1800,3600 --margin 1.05,1.1,1.15,1.2,1.3,1.5 --out "$here/tune-large" \
    --log-level warn > /dev/null
  { cat "$here/tune-n20/tuned.csv"; tail -n +2 "$here/tune-large/tuned.csv"; } > "$here/tuned.csv"
fi
if [ "$which" = frontier ] || [ "$which" = both ]; then
  policies="rel-fnn-s1=checkpoint:$v/rel-fnn-s1/actor.skyckpt,rel-gru-s1=checkpoint:$v/rel-gru-s1/actor.skyckpt,rel-transformer-additive-s1=checkpoint:$v/rel-transformer-additive-s1/actor.skyckpt"
  # Every policy reads every other aircraft, as trained, to 100 aircraft; at 1,000 the
  # sequence models read their 16 nearest (docs/results/scale), the FNN its 3 as always.
  "$bin" frontier --profile paper --tuned-mvp "$here/tuned.csv" --aircraft 20,100 \
    --episodes 100,30 --policy "$policies" --out "$here" --log-level warn > /dev/null
  "$bin" frontier --profile paper --tuned-mvp "$here/tuned.csv" --aircraft 1000 --episodes 5 \
    --attention-k 16 --policy "$policies" --out "$here/n1000-k16" --log-level warn > /dev/null
fi
