#!/usr/bin/python3
"""Agent-steps per second through Python (issue #26) against the C++ simulator in the same run.

Usage: PYTHONPATH=build/python /usr/bin/python3 tests/benchmarks/python_env_bench.py [build]

- C++: build/bench/sim_bench's BM_StepRewardRelObs/20 (step + reward + relative observation,
  normalised, one env, one core) and BM_EnvLoopRelObs/20 (the same work as VectorEnv(64):
  64 envs in turn, Env::Step with the episode's measures, the observation, a new scenario
  every 150 steps), medians of 3 repetitions.
- VectorEnv: 64 envs x 20 aircraft, rel-fnn, one thread, random actions (a pool of 16
  pre-drawn (64, 20, 2) float64 arrays, cycled, so numpy's generator is not timed), auto-reset
  included (a new scenario every 150 steps), every output array made; and the same for the
  other observations and for 2 threads.
- parallel_env: the PettingZoo dict API, 20 aircraft, rel-fnn, one (2,) action per agent.
Each Python figure is the median of 3 runs of about 3 s.
"""

import json
import os
import platform
import subprocess
import sys
import time

import numpy as np

import skysep

BUILD = sys.argv[1] if len(sys.argv) > 1 else "build"


def cpu():
    """(model name, whether the CPU has avx512_bf16)."""
    model, bf16 = platform.processor(), False
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
            elif line.startswith("flags"):
                bf16 = "avx512_bf16" in line.split()
    return model, bf16


def cpp_rates():
    """Medians of 3 of the two C++ baselines: (BM_StepRewardRelObs/20/0, BM_EnvLoopRelObs/20);
    the second argument of the step benchmarks is the proximity index (0: auto)."""
    out = subprocess.run([os.path.join(BUILD, "bench", "sim_bench"),
                          "--benchmark_filter=^(BM_StepRewardRelObs/20/0|BM_EnvLoopRelObs/20)$",
                          "--benchmark_repetitions=3", "--benchmark_format=json"],
                         capture_output=True, text=True, check=True)
    rows = json.loads(out.stdout)["benchmarks"]
    med = {r["run_name"]: r["agent_steps/s"] for r in rows if r.get("aggregate_name") == "median"}
    return med["BM_StepRewardRelObs/20/0"], med["BM_EnvLoopRelObs/20"]


def vector_rate(observation, threads=1, num_envs=64, n=20, seconds=3.0):
    venv = skysep.VectorEnv(num_envs, num_aircraft=n, observation=observation, num_threads=threads)
    venv.reset(seed=1)
    rng = np.random.default_rng(0)
    pool = [rng.normal(0, 0.33, (num_envs, n, 2)) for _ in range(16)]
    steps, start = 0, time.perf_counter()
    while True:
        for a in pool:
            venv.step(a)
        steps += len(pool)
        el = time.perf_counter() - start
        if el >= seconds:
            return steps * num_envs * n / el


def parallel_rate(observation="rel-fnn", n=20, seconds=3.0):
    env = skysep.parallel_env(num_aircraft=n, observation=observation)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    pool = [{a: rng.normal(0, 0.33, 2) for a in env.possible_agents} for _ in range(16)]
    steps, start = 0, time.perf_counter()
    while True:
        for a in pool:
            if not env.agents:
                env.reset()
            env.step(a)
        steps += len(pool)
        el = time.perf_counter() - start
        if el >= seconds:
            return steps * n / el


def median3(f, *args, **kwargs):
    return float(np.median([f(*args, **kwargs) for _ in range(3)]))


def main():
    model, bf16 = cpu()
    print(f"CPU: {model} ({'with' if bf16 else 'no'} avx512_bf16); "
          f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}; "
          f"Python {platform.python_version()}, numpy {np.__version__}; "
          f"gymnasium {'yes' if skysep.HAVE_GYMNASIUM else 'no'}")
    cpp, loop = cpp_rates()
    print(f"C++ sim_bench BM_StepRewardRelObs/20 (one env stepped, no resets; median of 3): "
          f"{cpp / 1e6:.2f} M agent-steps/s")
    print(f"C++ sim_bench BM_EnvLoopRelObs/20 (64 envs in turn: Env::Step with the episode's "
          f"measures, resets; median of 3): {loop / 1e6:.2f} M agent-steps/s")
    rows = []
    for obs in ["rel-fnn", "abs-fnn", "rel-transformer", "abs-transformer"]:
        rows.append((f"VectorEnv(64), N = 20, {obs}, 1 thread", median3(vector_rate, obs)))
    rows.append(("VectorEnv(64), N = 20, rel-fnn, 2 threads", median3(vector_rate, "rel-fnn", 2)))
    rows.append(("parallel_env dict API, N = 20, rel-fnn", median3(parallel_rate)))
    rows.append(("parallel_env dict API, N = 20, rel-transformer", median3(parallel_rate, "rel-transformer")))
    print("| path | agent-steps/s | vs BM_StepRewardRelObs | vs BM_EnvLoopRelObs |")
    print("| --- | --- | --- | --- |")
    for name, r in rows:
        print(f"| {name} | {r / 1e6:.2f} M | {100 * r / cpp:.0f} % | {100 * r / loop:.0f} % |")


if __name__ == "__main__":
    main()
