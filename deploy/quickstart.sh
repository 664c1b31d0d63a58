#!/usr/bin/env bash
# Sets skysep up on a fresh Debian 12 machine and runs the main job. Works from any directory.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/install-deps.sh"
"$root/deploy/build.sh"
skysep="$root/build/skysep"
out="$root/runs/quickstart"
mkdir -p "$out"
"$skysep" --version
echo
echo "quickstart: training is not built yet ('skysep train' arrives with issues #4 and #5)."
echo "quickstart: meanwhile, the paper's two reference policies on 100 episodes of 20 aircraft:"
for policy in no-drift random; do
  "$skysep" eval --policy "$policy" --episodes 100 --seed 1 | tee "$out/eval-$policy.txt"
  echo
done
"$skysep" render --seed 1 --out "$out/scenario-seed1.png"
"$skysep" render --seed 1 --steps 150 --policy random --out "$out/random-seed1.png"
"$skysep" config > "$out/config.txtpb"
echo "quickstart: results, pictures and the config used are in $out"
