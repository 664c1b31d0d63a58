"""Shared by the ablations' overlay scripts: arms of one comparison on one figure, 100-episode
rolling means of reward, intrusions (log scale) and drift, the paper's best values dotted."""
import csv
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MEASURES = [("reward", "reward", max), ("intrusions", "intrusions per aircraft", min),
            ("drift_deg", "drift, deg", min)]
PAPER = {"reward": -3.65, "intrusions": 0.40, "drift_deg": 12.14}  # rel-fnn, Tables VI-VIII


def rolling(v, w=100):
    return [sum(v[k:k + w]) / w for k in range(len(v) - w + 1)]


def overlay(arms, title, out, episodes=None, legend_rows=1):
    """arms: (label, run directory, colour or None, line width). Draws the figure into `out` and
    returns each arm's best windows: {label: {measure: (value, window start)}}."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2 + 0.4 * legend_rows))
    best = {}
    for label, run, color, width in arms:
        with open(os.path.join(run, "episodes.csv")) as f:
            rows = list(csv.DictReader(f))[:episodes]
        best[label] = {}
        for ax, (key, _, pick) in zip(axes, MEASURES):
            r = rolling([float(row[key]) for row in rows])
            ax.plot(r, label=label, color=color, linewidth=width)
            b = pick(r)
            best[label][key] = (b, r.index(b))
    for ax, (key, name, _) in zip(axes, MEASURES):
        ax.axhline(PAPER[key], color="grey", linestyle=":", label="paper's best (10,000 episodes)")
        ax.set_title(name)
        ax.set_xlabel("episode: first of the 100-episode window")
        ax.grid(alpha=0.3)
    axes[1].set_yscale("log")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.04 + 0.045 * legend_rows, 1, 0.95))
    fig.savefig(out, dpi=90)
    print("wrote", out)
    return best
