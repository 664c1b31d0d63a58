#!/usr/bin/python3
"""The ablation's two arms on one figure: rel-fnn-s1 with the published networks (critics
trained on environment-unit actions) and with clean ones, 100-episode rolling means.
Run from the repository root: /usr/bin/python3 docs/results/atcenv-published/ablation-clean-networks/overlay.py
"""
import csv
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ARMS = [("atcenv networks (critics in environment units)", os.path.join(HERE, "..", "runs", "rel-fnn-s1")),
        ("clean networks", os.path.join(HERE, "runs", "rel-fnn-s1"))]
MEASURES = [("reward", "reward"), ("intrusions", "intrusions per aircraft"), ("drift_deg", "drift, deg")]
PAPER = {"reward": -3.65, "intrusions": 0.40, "drift_deg": 12.14}


def rolling(v, w=100):
    return [sum(v[k:k + w]) / w for k in range(len(v) - w + 1)]


fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
for label, run in ARMS:
    with open(os.path.join(run, "episodes.csv")) as f:
        rows = list(csv.DictReader(f))
    for ax, (key, title) in zip(axes, MEASURES):
        ax.plot(rolling([float(r[key]) for r in rows]), label=label)
for ax, (key, title) in zip(axes, MEASURES):
    ax.axhline(PAPER[key], color="grey", linestyle=":", label="paper's best (10,000 episodes)")
    ax.set_title(title)
    ax.set_xlabel("episode: first of the 100-episode window")
    ax.grid(alpha=0.3)
axes[1].set_yscale("log")
handles, labels = axes[0].get_legend_handles_labels()
fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False)
fig.suptitle("rel-fnn, atcenv profile, sac_value, seed 1: the critics' action units, one seed per arm")
fig.tight_layout(rect=(0, 0.08, 1, 0.95))
fig.savefig(os.path.join(HERE, "overlay.png"), dpi=90)
print("wrote", os.path.join(HERE, "overlay.png"))
