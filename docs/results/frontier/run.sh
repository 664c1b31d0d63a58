#!/usr/bin/env bash
# Issue #43: MVP tuned per traffic level on the validation set (seed 2000), then the
# safety-efficiency frontier on the held-out set (seed 1000), paper profile, at the training
# density (20 aircraft per 10,000 km^2). Run from the repository root; SKYSEP names the binary.
#   docs/results/frontier/run.sh [tune|tune1000|frontier|frontier1000|atcenv|both]
# (atcenv: the same at 20 and 100 aircraft for the 10,000-episode runs, into atcenv/)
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
fi
if [ "$which" = tune1000 ] || [ "$which" = both ]; then
  # At 1,000 aircraft the coarse grid's best has the shortest look-ahead, 300 s: shorter ones.
  "$bin" tune-mvp --profile paper --aircraft 1000 --episodes 5 --lookahead 60,120,300 \
    --margin 1.1,1.15,1.2 --out "$here/tune-n1000-short" --log-level warn > /dev/null
  # The better of the two grids' choices at 1,000 (both on the same 5 validation scenarios).
  /usr/bin/python3 - "$here" <<'PY'
import csv, sys
d = sys.argv[1]
rows = {}
for f in ("tune-n20/tuned.csv", "tune-large/tuned.csv", "tune-n1000-short/tuned.csv"):
    for r in csv.DictReader(open(f"{d}/{f}")):
        n = int(r["aircraft"])
        if n not in rows or float(r["los_per_aircraft_hour"]) < float(rows[n]["los_per_aircraft_hour"]):
            rows[n] = r
with open(f"{d}/tuned.csv", "w", newline="") as out:
    w = csv.DictWriter(out, fieldnames=list(next(iter(rows.values())).keys()), lineterminator="\n")
    w.writeheader()
    for n in sorted(rows):
        w.writerow(rows[n])
PY
fi
policies="rel-fnn-s1=checkpoint:$v/rel-fnn-s1/actor.skyckpt,rel-gru-s1=checkpoint:$v/rel-gru-s1/actor.skyckpt,rel-transformer-additive-s1=checkpoint:$v/rel-transformer-additive-s1/actor.skyckpt"
if [ "$which" = frontier ] || [ "$which" = both ]; then
  # Every policy reads every other aircraft, as trained, to 100 aircraft; at 1,000 the
  # sequence models read their 16 nearest (docs/results/scale), the FNN its 3 as always.
  "$bin" frontier --profile paper --tuned-mvp "$here/tuned.csv" --aircraft 20,100 \
    --episodes 100,30 --policy "$policies" --out "$here" --log-level warn > /dev/null
fi
if [ "$which" = frontier1000 ] || [ "$which" = both ]; then
  "$bin" frontier --profile paper --tuned-mvp "$here/tuned.csv" --aircraft 1000 --episodes 5 \
    --attention-k 16 --policy "$policies" --out "$here/n1000-k16" --log-level warn > /dev/null
fi
if [ "$which" = atcenv ]; then
  a=$here/atcenv
  l=docs/results/long/runs
  "$bin" tune-mvp --profile atcenv --aircraft 20 --episodes 200 --out "$a/tune-n20" --log-level warn > /dev/null
  "$bin" tune-mvp --profile atcenv --aircraft 100 --episodes 30 --lookahead 120,300,600,1800,3600 \
    --margin 1.05,1.1,1.15,1.2,1.3,1.5 --out "$a/tune-n100" --log-level warn > /dev/null
  { cat "$a/tune-n20/tuned.csv"; tail -n +2 "$a/tune-n100/tuned.csv"; } > "$a/tuned.csv"
  "$bin" frontier --profile atcenv --tuned-mvp "$a/tuned.csv" --aircraft 20,100 --episodes 100,30 \
    --policy "rel-fnn-long-s1=checkpoint:$l/rel-fnn-s1/actor.skyckpt,rel-transformer-long-s1=checkpoint:$l/rel-transformer-s1/actor.skyckpt" \
    --out "$a" --log-level warn > /dev/null
fi
