#!/usr/bin/env bash
# The committed checkpoints after `skysep checkpoint upgrade` (format 1, a TorchScript archive,
# to format 2, a tensor table): each re-evaluated on the first K scenarios of the held-out set
# its results were measured on, every per-scenario row compared field for field with the
# committed one (compare_rows.py). Run from the repository root.
#   docs/results/format2/check.sh [K=40]
set -euo pipefail
k=${1:-40}
bin=${SKYSEP:-build/skysep}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cmp_rows() { /usr/bin/python3 docs/results/format2/compare_rows.py "$1" "$2"; }
v=docs/results/variants/runs
p=""
for m in rel-fnn rel-transformer-additive rel-transformer-decay rel-gru; do
  for s in 1 2 3; do
    [ -f "$v/$m-s$s/actor.skyckpt" ] && p+="${p:+,}$m-s$s=checkpoint:$v/$m-s$s/actor.skyckpt"
  done
done
"$bin" eval --profile paper --episodes "$k" --seed 1000 --deterministic --policy "$p" \
  --scenarios-csv "$out/variants.csv" --log-level warn > /dev/null
cmp_rows $v/heldout-seeds/heldout_scenarios.csv "$out/variants.csv"
l=docs/results/long/runs
"$bin" eval --profile atcenv --episodes "$k" --seed 1000 --deterministic \
  --policy "rel-fnn-s1=checkpoint:$l/rel-fnn-s1,rel-transformer-s1=checkpoint:$l/rel-transformer-s1" \
  --scenarios-csv "$out/long.csv" --log-level warn > /dev/null
cmp_rows docs/results/long/heldout_scenarios.csv "$out/long.csv"
b=docs/results/batch-unit
"$bin" eval --profile atcenv --episodes "$k" --seed 1000 --deterministic \
  --policy "agent-rows=checkpoint:$b/agent-rows/runs/rel-fnn-s1,joint-steps=checkpoint:$b/joint-steps/runs/rel-fnn-s1" \
  --scenarios-csv "$out/batch.csv" --log-level warn > /dev/null
cmp_rows $b/heldout_scenarios.csv "$out/batch.csv"
# The full checkpoints beside the actor files hold the same actor.
for d in $l/rel-fnn-s1 $l/rel-transformer-s1 $b/agent-rows/runs/rel-fnn-s1 $b/joint-steps/runs/rel-fnn-s1; do
  "$bin" eval --profile atcenv --episodes 5 --seed 1000 --deterministic \
    --policy "a=checkpoint:$d/actor.skyckpt,c=checkpoint:$d/checkpoint.skyckpt" \
    --scenarios-csv "$out/pair.csv" --log-level warn > /dev/null
  /usr/bin/python3 - "$out/pair.csv" "$d" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
a = [{k: v for k, v in r.items() if k != "policy"} for r in rows if r["policy"] == "a"]
c = [{k: v for k, v in r.items() if k != "policy"} for r in rows if r["policy"] == "c"]
assert a == c and a, f"{sys.argv[2]}: the actor file and the full checkpoint fly differently"
print(f"check: {sys.argv[2]}: actor.skyckpt and checkpoint.skyckpt fly alike ({len(a)} scenarios)")
PY
done
# The quickstart's stochastic evaluation (seed 7, 100 scenarios): its eval.txt again.
q=docs/results/runtime-28/quickstart-d16b25b
"$bin" eval --policy "checkpoint:$q/actor.skyckpt,mvp,no-drift" --episodes 100 --seed 7 \
  --log-level warn > "$out/eval.txt"
if diff <(tail -n +3 $q/eval.txt) <(tail -n +3 "$out/eval.txt") > "$out/eval.diff"; then
  echo "check: $q/eval.txt reproduced (its table, 100 scenarios)"
else
  echo "check: $q/eval.txt differs:"; head -20 "$out/eval.diff"; exit 1
fi
echo "check: every upgraded checkpoint flies as it did"
