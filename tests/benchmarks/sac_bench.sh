#!/usr/bin/env bash
# The SAC update benchmark (issue #4): the C++ updates and GEMM bound, then the same FNN update
# in Python PyTorch (Debian's python3-torch) under the same BLAS settings, 1 and 2 threads.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
"$root/build/bench/sac_bench" "$@"
if ! /usr/bin/python3 -c "import torch" 2>/dev/null; then
  echo "sac_bench.sh: python3-torch is not installed (apt-get install python3-torch); skipping Python"
  exit 0
fi
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"
jemalloc=/usr/lib/x86_64-linux-gnu/libjemalloc.so.2
for rows in 2048 40960; do
  for t in 1 2; do
    iters=30; [ "$rows" -gt 2048 ] && iters=3
    /usr/bin/python3 "$root/tests/benchmarks/sac_update.py" --rows "$rows" --threads "$t" --iters "$iters"
    # The same with skysep's heap (jemalloc, decay off), to separate allocator from framework.
    MALLOC_CONF=dirty_decay_ms:-1,muzzy_decay_ms:-1 LD_PRELOAD="$jemalloc" \
      /usr/bin/python3 "$root/tests/benchmarks/sac_update.py" --rows "$rows" --threads "$t" \
      --iters "$iters" | sed 's/^python_fnn_update/python_fnn_update+jemalloc/'
  done
done
