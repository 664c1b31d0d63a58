# Figures 6-8 of the paper from `skysep report`'s curves.csv (built into the skysep binary and
# run with Debian's python3 + python3-matplotlib): reward, intrusions (log scale) and drift
# against episode, every method on one plot, as 100-episode rolling means (the mean over seeds,
# with the seeds' range shaded when there are several; trailing means, over fewer episodes at
# the start). Figure 6 adds the first 1,500 episodes enlarged when runs are longer than that.  usage: python3 - CURVES_CSV OUT_DIR WINDOW
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

curves_csv, out_dir, window = sys.argv[1], sys.argv[2], int(sys.argv[3])
series = defaultdict(lambda: defaultdict(dict))  # method -> seed -> measure -> [values]
order = []
with open(curves_csv) as f:
    for row in csv.DictReader(f):
        m = row["method"]
        if m not in order:
            order.append(m)
        per_seed = series[m][row["seed"]]
        for k in ("reward", "intrusions", "drift_deg"):
            per_seed.setdefault(k, []).append(float(row[k]))


def rolling(v, w):
    """Trailing mean over the last w values (fewer at the start), one per episode."""
    out, s = [], 0.0
    for i, x in enumerate(v):
        s += x
        if i >= w:
            s -= v[i - w]
        out.append(s / min(i + 1, w))
    return out


def band(method, measure):
    runs = [rolling(s[measure], window) for s in series[method].values() if measure in s]
    n = min(len(r) for r in runs)
    rows = [r[:n] for r in runs]
    mean = [sum(col) / len(col) for col in zip(*rows)]
    lo = [min(col) for col in zip(*rows)]
    hi = [max(col) for col in zip(*rows)]
    x = list(range(1, n + 1))  # the episode that ends each window (1-based)
    return x, mean, lo, hi, len(rows)


styles = {"no-drift": dict(color="black", linestyle="--"), "random": dict(color="grey", linestyle=":")}


def plot(ax, measure, limit=None):
    for m in order:
        x, mean, lo, hi, seeds = band(m, measure)
        if limit is not None:
            k = sum(1 for e in x if e <= limit)
            x, mean, lo, hi = x[:k], mean[:k], lo[:k], hi[:k]
        label = m if seeds == 1 else f"{m} ({seeds} seeds)"
        line, = ax.plot(x, mean, label=label, linewidth=1.2, **styles.get(m, {}))
        if seeds > 1:
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.15, linewidth=0)
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("episode")


longest = max(len(s["reward"]) for m in series.values() for s in m.values())


def figure(name, measure, ylabel, log=False, zoom=False):
    if zoom and longest > 1500:
        fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw=dict(width_ratios=[3, 2]))
        axes = [(a, None), (b, 1500)]
        b.set_title("first 1,500 episodes")
    else:
        fig, a = plt.subplots(figsize=(8, 4.5))
        axes = [(a, None)]
    for ax, limit in axes:
        plot(ax, measure, limit)
        ax.set_ylabel(ylabel)
        if log:
            ax.set_yscale("log")
    axes[0][0].legend(fontsize=8)
    axes[0][0].set_title(f"{ylabel}, trailing {window}-episode mean")
    fig.tight_layout()
    fig.savefig(f"{out_dir}/{name}", dpi=110)
    plt.close(fig)


figure("fig6_reward.png", "reward", "reward", zoom=True)
figure("fig7_intrusions.png", "intrusions", "intrusions per aircraft", log=True)
figure("fig8_drift.png", "drift_deg", "drift (deg)")
