#!/usr/bin/env bash
# Issue #11: before (a worktree of commit ad1fe2c in /work/before, built) and after (/work/main)
# back to back on this machine; round 2 ran the same with "for tree in before after".
set -u
out=/tmp/bench_out; mkdir -p $out
for tree in after before; do
  root=/work/main; [ $tree = before ] && root=/work/before
  $root/build/bench/sim_bench --benchmark_filter='BM_StepRewardRelObs/20|BM_StepWithReward/20' --benchmark_min_time=2 > $out/sim_$tree.txt 2>&1
  $root/build/bench/sac_bench --benchmark_filter='BM_SacUpdate/1/0/[12]/0/' > $out/sac_$tree.txt 2>&1
done
for tree in after before; do
  root=/work/main; [ $tree = before ] && root=/work/before
  rm -rf /tmp/ib_$tree
  /usr/bin/time -f "%e s wall" $root/build/skysep train --transport inproc --run-id ib --episodes 40 --architecture rel-fnn \
    --set run.out_dir=/tmp/ib_$tree --set learner.batch_mode=agent_rows --set replay.min_size_transitions=8192 > $out/inproc_$tree.txt 2>&1
done
for tree in after before; do
  root=/work/main; [ $tree = before ] && root=/work/before
  bash $root/tests/benchmarks/runtime_bench.sh 30 > $out/runtime_$tree.txt 2>&1
done
echo finished > $out/done
