#!/usr/bin/env bash
# skysep export --onnx for every architecture it builds (abs-fnn, rel-fnn in both profiles; the
# clean rel-transformer), each model run in ONNX Runtime (npm onnxruntime-node, deploy/.node/)
# on about 10,000 observations of held-out flights recorded with LibTorch's outputs: the largest
# difference must be <= 1e-5, in one batch and in smaller ones (the batch is a dynamic
# dimension; the transformer's aircraft too: scenes of 5, 20 and 80 aircraft, one file). Then
# bad input: a damaged checkpoint, a format-1 file, an architecture not built yet.
#   onnx_export_test.sh SKYSEP SOURCE_DIR        (exit 77: onnxruntime-node is not installed)
set -euo pipefail
skysep=$1
src=$2
modules="$src/deploy/.node/node_modules"
if [ ! -f "$modules/onnxruntime-node/package.json" ]; then
  echo "SKIP: onnxruntime-node is not installed in deploy/.node (deploy/install-deps.sh --test)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check() { NODE_PATH="$modules" node "$src/tests/export/ort_check.js" "$@"; }
# A trained actor of each FNN: the committed rel-fnn (paper), abs-fnn (atcenv) and rel-fnn
# (atcenv) trained for two episodes here (the numbers, not the skill, are compared).
for arch in abs-fnn rel-fnn; do
  "$skysep" train --transport inproc --architecture $arch --episodes 2 --run-id $arch \
    --set run.out_dir="$tmp/runs" --set env.profile=atcenv --set learner.batch_size=64 \
    --set replay.min_size_transitions=2000 --log-level warn > /dev/null
done
for run in "$src/docs/results/variants/runs/rel-fnn-s1" "$tmp/runs/abs-fnn" "$tmp/runs/rel-fnn" \
           "$src/docs/results/variants/runs/rel-transformer-decay-s1"; do
  out="$tmp/$(basename "$run")-$(grep -o 'profile: [A-Z]*' "$run/config.txtpb" | head -1 | cut -d' ' -f2)"
  "$skysep" export --onnx "$run" --out "$out/policy.onnx" --check-rows 10000 > /dev/null
  grep -q '"format": "skysep policy 1"' "$out/policy.json"
  check "$out/policy.onnx" 1e-5
  check "$out/policy.onnx" 1e-5 7
done
expect_fail() {  # CODE PATTERN COMMAND...
  local code=$1 pattern=$2; shift 2
  set +e; local said; said=$("$@" 2>&1); local rc=$?; set -e
  if [ $rc -ne "$code" ] || ! grep -q -- "$pattern" <<< "$said"; then
    echo "FAIL: '$*' exited $rc (want $code) saying: $said (want '$pattern')"; exit 1
  fi
}
cp "$tmp/runs/abs-fnn/actor.skyckpt" "$tmp/damaged.skyckpt"
printf 'X' | dd of="$tmp/damaged.skyckpt" bs=1 seek=5000 conv=notrunc status=none
expect_fail 1 "checksum mismatch" "$skysep" export --onnx "$tmp/damaged.skyckpt" --out "$tmp/d.onnx"
expect_fail 1 "format-1 checkpoint" "$skysep" export --onnx "$src/tests/data/format1-rel-fnn-actor.skyckpt" --out "$tmp/f.onnx"
expect_fail 3 "not built yet" "$skysep" export --onnx "$src/docs/results/variants/runs/rel-gru-s1" --out "$tmp/g.onnx"
[ ! -e "$tmp/d.onnx" ] && [ ! -e "$tmp/f.onnx" ] && [ ! -e "$tmp/g.onnx" ]
echo "onnx_export_test: passed"
