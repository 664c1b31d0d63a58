# The time-to-beat figure: per seed, the paired difference in LoS events per aircraft-hour
# (kept actor - tuned MVP, 95 % interval) and in extra path against the training wall time at
# which the actor was kept; below zero is better than the tuned MVP.
# usage: /usr/bin/python3 docs/results/beat-mvp/plot.py ROWS_CSV OUT_PNG
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

rows = list(csv.DictReader(open(sys.argv[1])))
seeds = sorted({r["seed"] for r in rows}, key=int)
fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
for ax, (key, title) in zip(axes, [("los", "LoS events per aircraft-hour, policy - tuned MVP"),
                                   ("path", "extra path (%), policy - tuned MVP")]):
    for s in seeds:
        mine = sorted((r for r in rows if r["seed"] == s), key=lambda r: float(r["train_wall_s"]))
        t = [float(r["train_wall_s"]) / 60 for r in mine]
        d = [float(r[f"{key}_diff"]) for r in mine]
        lo = [float(r[f"{key}_diff"]) - float(r[f"{key}_lo"]) for r in mine]
        hi = [float(r[f"{key}_hi"]) - float(r[f"{key}_diff"]) for r in mine]
        ax.errorbar(t, d, yerr=[lo, hi], marker="o", ms=3, capsize=2, label=f"seed {s}")
    ax.axhline(0, color="k", lw=0.8)
    ax.axvline(10, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("training wall time (min, 2-core machine)")
    ax.set_title(title, fontsize=10)
    if key == "los":
        ax.set_yscale("symlog", linthresh=0.3)
    ax.grid(alpha=0.3)
axes[0].legend(fontsize=8)
fig.suptitle("rel-fnn, deploy/protocols/fast.txtpb, against mvp:3600:1.15 on 500 held-out "
             "scenarios (seed 1000, paper profile, 20 aircraft)", fontsize=10)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
