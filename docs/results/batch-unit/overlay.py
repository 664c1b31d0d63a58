#!/usr/bin/python3
"""The batch-unit ablation on one figure: rel-fnn-s1 with the published set, batches of 2048
joint steps against 2048 agent rows (both bf16, this folder), with the two fp32 agent-row runs of
the same seed beside them for the run-to-run spread (atcenv-published/, and the first 1,000
episodes of long/), 100-episode rolling means. Prints each line's best windows.
Run from anywhere: /usr/bin/python3 docs/results/batch-unit/overlay.py
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.dirname(HERE)
sys.path.insert(0, RESULTS)
from overlay import overlay  # noqa: E402  (docs/results/overlay.py)

best = overlay(
    [("2048 joint steps (x 20 aircraft), bf16", os.path.join(HERE, "joint-steps", "runs", "rel-fnn-s1"), None, 2.0),
     ("2048 agent rows, bf16", os.path.join(HERE, "agent-rows", "runs", "rel-fnn-s1"), None, 2.0),
     ("2048 agent rows, fp32 (atcenv-published/)", os.path.join(RESULTS, "atcenv-published", "runs", "rel-fnn-s1"), "0.55", 1.0),
     ("2048 agent rows, fp32 (long/, first 1,000)", os.path.join(RESULTS, "long", "runs", "rel-fnn-s1"), "0.75", 1.0)],
    "rel-fnn, published set (atcenv profile, sac_value, atcenv networks), seed 1: the batch unit",
    os.path.join(HERE, "overlay.png"), episodes=1000, legend_rows=2)
for label, b in best.items():
    print(f"{label}: best windows " + ", ".join(f"{k} {v:.2f} ({e})" for k, (v, e) in b.items()))
