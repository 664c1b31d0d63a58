#!/usr/bin/env python3
"""The data-parallel learner's scaling model (issue #15), from learner_scaling_bench.sh output.

Update time on K machines = compute / K + all-reduce(K), the all-reduce a ring (Gloo's) over
K ranks: per call 2 (K - 1) steps of (per-step overhead + link latency), and 2 (K - 1) / K of
the payload over the link. The per-step software overhead and the payload are measured here;
the links' latency and bandwidth are assumptions (stated in the output). The replay machine's
link carries every batch once: a floor under the update time, overlapped with compute by the
prefetch.

  tests/benchmarks/learner_scaling_model.py docs/results/learner-scaling/bench.txt
"""
import re
import statistics
import sys

PAPER_UPDATES = 187_500          # deploy/protocols/paper.txtpb: 10,000 episodes x 150 steps / 8
BUDGET_S = 8 * 3600
CALLS = 3                        # per update: critics, actor + alpha, the stop vote
BATCH_BYTES = 2048 * 2 * 770     # per update out of the replay: state and next state, 770 B per
                                 # joint step (the replay table's size per joint step)
LINKS = {"1 GbE": (117e6, 50e-6), "10 GbE": (1.17e9, 20e-6)}  # bytes/s, one-way latency (s)
# bf16 update at 2048 joint steps, 2 threads, on the avx512_bf16 machine of issue #13 (mean of
# its runs A and B, docs/benchmarks.md).
BF16_MS = {"abs-fnn": 348.0, "rel-fnn": 350.5, "abs-transformer": 440.0, "rel-transformer": 491.5}


def parse(path):
    upd, sweep = {}, []
    for line in open(path):
        f = dict(kv.split("=", 1) for kv in line.split()[1:] if "=" in kv)
        if line.startswith("update "):
            upd.setdefault((f["arch"], int(f["ranks"]), int(f["rank"])), []).append(f)
        elif line.startswith("allreduce "):
            sweep.append((int(f["bytes"]), float(f["median_ms"]) / 1e3))
    return upd, sweep


def fit(sweep):
    """Least squares t = a + b * bytes over the sweep (two ranks: 2 ring steps per call)."""
    n = len(sweep)
    mx = sum(b for b, _ in sweep) / n
    my = sum(t for _, t in sweep) / n
    b = sum((x - mx) * (y - my) for x, y in sweep) / sum((x - mx) ** 2 for x, _ in sweep)
    return my - b * mx, b


def main(path):
    upd, sweep = parse(path)
    a, b = fit(sweep)
    step_overhead = a / 2  # K = 2: two ring steps per call
    print(f"all-reduce between two processes on this machine: {a * 1e3:.3f} ms per call + "
          f"{b * 1e9:.3f} ns per byte ({1 / b / 1e9:.2f} GB/s); per ring step {step_overhead * 1e3:.3f} ms")
    for arch in sorted({k[0] for k in upd}):
        one = [float(f["median_ms"]) for f in upd.get((arch, 1, 0), [])]
        two = [float(f["median_ms"]) for f in upd.get((arch, 2, 0), [])]
        coll = [min(float(f0["collective_ms"]), float(f1["collective_ms"]))
                for f0, f1 in zip(upd.get((arch, 2, 0), []), upd.get((arch, 2, 1), []))]
        payload = int(upd[(arch, 2, 0)][0]["collective_bytes"])
        print(f"\n{arch}: K=1 (2 threads) {', '.join(f'{x:.0f}' for x in one)} ms; "
              f"K=2 (1 thread each) {', '.join(f'{x:.0f}' for x in two)} ms per update; "
              f"all-reduce payload {payload:,} B per update, time in collectives (the less-waiting "
              f"rank) {', '.join(f'{x:.1f}' for x in coll)} ms")
        compute_here = statistics.median(one)
        for label, compute in ((f"this machine, fp32 ({compute_here:.0f} ms)", compute_here),
                               (f"the avx512_bf16 machine of issue #13, bf16 ({BF16_MS[arch]:.0f} ms)",
                                BF16_MS[arch])):
            print(f"  paper protocol ({PAPER_UPDATES:,} updates), machines like {label}:")
            for link, (bw, lat) in LINKS.items():
                rows = []
                first = None
                for k in range(1, 65):
                    ar = 0.0 if k == 1 else CALLS * 2 * (k - 1) * (step_overhead + lat) + \
                        2 * (k - 1) / k * payload / bw
                    t = max(compute / 1e3 / k + ar, BATCH_BYTES / bw if k > 1 else 0)
                    hours = t * PAPER_UPDATES / 3600
                    if first is None and t * PAPER_UPDATES <= BUDGET_S:
                        first = (k, t, hours)
                    if k in (1, 2, 4, 8, 16, 32):
                        rows.append(f"K={k}: {t * 1e3:.0f} ms ({hours:.1f} h)")
                best = f"under 8 h from K = {first[0]} ({first[1] * 1e3:.0f} ms, {first[2]:.1f} h)" \
                    if first else "never under 8 h up to K = 64"
                print(f"    {link}: {'; '.join(rows)}; {best}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/results/learner-scaling/bench.txt")
