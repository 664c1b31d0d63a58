#!/usr/bin/python3
"""The two arms against each other: joint-steps minus agent-rows, per held-out scenario, with a
95 % paired t interval, from heldout_scenarios.csv (what evaluate.sh wrote).
Run: /usr/bin/python3 docs/results/batch-unit/paired.py"""
import csv
import math
import os
import statistics

HERE = os.path.dirname(os.path.abspath(__file__))
MEASURES = ["los_per_aircraft_hour", "intrusions", "drift_deg", "reward", "heading_change_deg",
            "speed_change_mps", "extra_path_pct"]
T975 = {499: 1.9647}  # Student's t, 0.975 quantile, 499 degrees of freedom

rows = {}
with open(os.path.join(HERE, "heldout_scenarios.csv")) as f:
    for r in csv.DictReader(f):
        rows.setdefault(r["policy"], {})[int(r["scenario"])] = r
joint, agent = rows["joint-steps"], rows["agent-rows"]
scenarios = sorted(set(joint) & set(agent))
print(f"joint-steps - agent-rows over {len(scenarios)} held-out scenarios (95 % paired t interval)")
for m in MEASURES:
    d = [float(joint[s][m]) - float(agent[s][m]) for s in scenarios]
    mean, se = statistics.fmean(d), statistics.stdev(d) / math.sqrt(len(d))
    t = T975[len(d) - 1]
    print(f"  {m:24s} {mean:+.4f} [{mean - t * se:+.4f}, {mean + t * se:+.4f}]")
