# The figure of `skysep stress` (built into the skysep binary, run with Debian's python3 +
# python3-matplotlib): per condition, one bar per policy for LoS events per aircraft-hour (with
# the paired interval against the first policy drawn on the others), the 1st percentile of
# minimum separation and near mid-air collisions per aircraft-hour.
# usage: python3 - STRESS_SUMMARY_CSV OUT_DIR
import csv
import sys
from collections import OrderedDict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

summary_csv, out_dir = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open(summary_csv)))
conditions = list(OrderedDict.fromkeys(r["condition"] for r in rows))
policies = list(OrderedDict.fromkeys(r["policy"] for r in rows))
cell = {(r["condition"], r["policy"]): r for r in rows}

PANELS = [
    ("los_per_aircraft_hour", "LoS events per aircraft-hour", True),
    ("min_separation_p1", "min separation, 1st percentile (x S)", False),
    ("nmac_per_aircraft_hour", "NMAC per aircraft-hour", False),
]
fig, axes = plt.subplots(len(PANELS), 1, figsize=(max(8, 0.9 * len(conditions) + 3), 10),
                         sharex=True)
width = 0.8 / max(1, len(policies))
for ax, (key, title, log) in zip(axes, PANELS):
    values = []
    for k, p in enumerate(policies):
        xs, ys = [], []
        for c, cond in enumerate(conditions):
            r = cell.get((cond, p))
            if r is None:
                continue
            xs.append(c - 0.4 + width * (k + 0.5))
            ys.append(float(r[key]))
        values += ys
        ax.bar(xs, ys, width, label=p)
    if log and values and min(v for v in values if v > 0) * 10 < max(values):
        ax.set_yscale("symlog", linthresh=0.1)
    ax.set_ylabel(title, fontsize=8)
    ax.grid(axis="y", alpha=0.3)
axes[0].legend(fontsize=7, ncol=min(4, len(policies)))
axes[-1].set_xticks(range(len(conditions)))
axes[-1].set_xticklabels(conditions, rotation=30, ha="right", fontsize=8)
fig.suptitle("skysep stress: each condition on the same scenarios for every policy")
fig.tight_layout()
fig.savefig(f"{out_dir}/stress.png", dpi=110)
