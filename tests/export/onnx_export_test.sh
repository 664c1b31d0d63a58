#!/usr/bin/env bash
# skysep export --onnx for every architecture it builds (abs-fnn, rel-fnn in both profiles; both
# clean transformers, dot and additive attention; rel-gru; the published code's relative
# transformer), each model run in ONNX Runtime (npm onnxruntime-node, deploy/.node/) on about
# 10,000 observations of held-out flights recorded with LibTorch's outputs: the largest
# difference must be within the bound, in one batch and in smaller ones (the batch is a dynamic
# dimension; the transformers' aircraft too: scenes of 5, 20 and 80 aircraft, one file). Then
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
# An actor of each architecture export builds, trained for two episodes here (abs-fnn and
# rel-fnn in both profiles, both transformers with dot and with additive attention, rel-gru, the
# atcenv relative transformer): the numbers, not the skill, are compared, at the 1e-5 bound. Then
# the committed trained actors (rel-fnn, rel-transformer dot and additive, rel-gru, the long
# run's atcenv transformer): their larger weights carry float rounding further (up to 9.4e-6 on
# the development machine, docs/export.md), and another CPU's kernels round differently, so they
# are held to 2e-5.
train() {  # RUN_ID ARGS...
  local id=$1; shift
  "$skysep" train --transport inproc --episodes 2 --run-id "$id" --set run.out_dir="$tmp/runs" \
    --set learner.batch_size=64 --set replay.min_size_transitions=2000 --log-level warn "$@" > /dev/null
}
for profile in paper atcenv; do
  train abs-fnn-$profile --architecture abs-fnn --set env.profile=$profile
  train rel-fnn-$profile --architecture rel-fnn --set env.profile=$profile
done
for arch in abs-transformer rel-transformer; do
  train $arch --architecture $arch
  train $arch-additive --architecture $arch --set learner.attention=additive
done
train rel-gru --architecture rel-gru
train rel-transformer-atcenv --architecture rel-transformer --set env.profile=atcenv \
  --set learner.networks=atcenv
export_and_check() {  # RUN BOUND
  local out="$tmp/out/$(basename "$1")"
  "$skysep" export --onnx "$1" --out "$out/policy.onnx" --check-rows 10000 > /dev/null
  grep -q '"format": "skysep policy 1"' "$out/policy.json"
  "$skysep" export --verify "$out/policy.onnx" | grep -q "agrees with"
  check "$out/policy.onnx" "$2"
  check "$out/policy.onnx" "$2" 7
}
for run in "$tmp"/runs/*; do export_and_check "$run" 1e-5; done
# Not built yet: the published code's absolute transformer.
train abs-transformer-atcenv --architecture abs-transformer --set env.profile=atcenv \
  --set learner.networks=atcenv
v="$src/docs/results/variants/runs"
for run in "$v/rel-fnn-s1" "$v/rel-transformer-decay-s1" "$v/rel-transformer-additive-s1" \
           "$v/rel-gru-s1" "$src/docs/results/long/runs/rel-transformer-s1"; do
  export_and_check "$run" 2e-5
done
expect_fail() {  # CODE PATTERN COMMAND...
  local code=$1 pattern=$2; shift 2
  set +e; local said; said=$("$@" 2>&1); local rc=$?; set -e
  if [ $rc -ne "$code" ] || ! grep -q -- "$pattern" <<< "$said"; then
    echo "FAIL: '$*' exited $rc (want $code) saying: $said (want '$pattern')"; exit 1
  fi
}
cp "$tmp/runs/abs-fnn-atcenv/actor.skyckpt" "$tmp/damaged.skyckpt"
printf 'X' | dd of="$tmp/damaged.skyckpt" bs=1 seek=5000 conv=notrunc status=none
expect_fail 1 "checksum mismatch" "$skysep" export --onnx "$tmp/damaged.skyckpt" --out "$tmp/d.onnx"
expect_fail 1 "format-1 checkpoint" "$skysep" export --onnx "$src/tests/data/format1-rel-fnn-actor.skyckpt" --out "$tmp/f.onnx"
expect_fail 3 "not built yet" "$skysep" export --onnx "$tmp/runs/abs-transformer-atcenv" --out "$tmp/g.onnx"
[ ! -e "$tmp/d.onnx" ] && [ ! -e "$tmp/f.onnx" ] && [ ! -e "$tmp/g.onnx" ]
# A policy.json that disagrees with its network: refused naming the field.
tamper() {  # EXPORT SED_EXPR CODE PATTERN
  rm -rf "$tmp/t" && cp -r "$tmp/out/$1" "$tmp/t"
  sed -i "$2" "$tmp/t/policy.json"
  expect_fail "$3" "$4" "$skysep" export --verify "$tmp/t/policy.onnx"
}
tamper rel-fnn-paper 's/"shape": \["batch", 18\]/"shape": ["batch", 19]/' 2 \
  "observation.shape: \[\"batch\", 19\], but the model's input 'observation' is \[\"batch\", 18\]"
tamper rel-fnn-paper '/"name": "n3.dist"/d' 2 "observation.features: 17 features, but the model's input 'observation' has 18 columns"
tamper rel-fnn-paper 's/"opset": 13/"opset": 12/' 2 "opset: 12, but the model imports opset 13"
tamper rel-fnn-paper 's/"log_std": "/"sigma": "/' 2 "outputs: does not describe the model's output 'log_std'"
tamper rel-fnn-paper 's/"model": "policy.onnx"/"model": "other.onnx"/' 2 "model: 'other.onnx', but it sits beside 'policy.onnx'"
tamper rel-fnn-paper '1s/{/[/' 2 "policy.json: not JSON"
tamper rel-transformer 's/"mask": \["scenes", "aircraft"\]/"mask": ["scenes", 20]/' 2 \
  "observation.inputs.mask: \[\"scenes\", 20\], but the model's input 'mask' is"
tamper rel-transformer 's/"mask": \["scenes", "aircraft"\]/"weights": ["scenes", "aircraft"]/' 2 \
  "does not name the model's input 'mask'"
echo "onnx_export_test: passed"
