#!/usr/bin/env bash
# Data-parallel learners on this machine (issue #15): updates/s at 2048 joint steps of one
# learner on 2 threads against two ranks of 1 thread each (1024 joint steps each, gradients
# all-reduced over loopback), twice in turn (A B A B); then the all-reduce's cost per call and
# per byte between two processes. Results: docs/benchmarks.md, "Data-parallel learners".
#   tests/benchmarks/learner_scaling_bench.sh [ARCH...]   (default: rel-fnn rel-transformer)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="$root/build/bench/learner_scaling_bench"
[[ -x "$bin" ]] || { echo "build it first: cmake --build build --target learner_scaling_bench"; exit 2; }
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
port=$((7400 + 250 * 119 + 150))  # domain 119: the benchmark scripts'
archs=("$@"); [[ ${#archs[@]} -gt 0 ]] || archs=(rel-fnn rel-transformer)
echo "# $(date -u +%FT%TZ) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-unset}"
for arch in "${archs[@]}"; do
  for round in 1 2; do
    echo "# $arch, round $round"
    "$bin" --arch "$arch" --threads 2 --updates 6
    "$bin" --arch "$arch" --threads 1 --updates 6 --ranks 2 --rank 1 --port "$port" > /tmp/lsb_rank1.$$ &
    "$bin" --arch "$arch" --threads 1 --updates 6 --ranks 2 --rank 0 --port "$port"
    wait
    cat /tmp/lsb_rank1.$$; rm -f /tmp/lsb_rank1.$$
  done
done
echo "# all-reduce between two processes, 1 thread each"
"$bin" --sweep --threads 1 --rank 1 --port "$port" &
"$bin" --sweep --threads 1 --rank 0 --port "$port"
wait
