# Figures 6-8 of the paper from `skysep report`'s curves.csv (built into the skysep binary and
# run with Debian's python3 + python3-matplotlib): reward, intrusions (log scale) and drift
# against episode, every method on one plot. Each point is a WINDOW-episode rolling mean at
# the 0-based index of the window's first episode (window k covers episodes k+1 ... k+WINDOW):
# the tables' convention, so a table's best value and episode is a point of its curve. Several
# seeds: their mean, with the seeds' range shaded. The paper's best values (Tables VI-VIII) are
# dotted lines in the method's colour, with a marker at the paper's episode when it lies on the
# plot; thin vertical ticks mark where a run was resumed. Figure 6 adds the first 1,500
# episodes enlarged when runs are longer than that.  usage: python3 - CURVES_CSV OUT_DIR WINDOW
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator  # noqa: E402

curves_csv, out_dir, window = sys.argv[1], sys.argv[2], int(sys.argv[3])
series = defaultdict(lambda: defaultdict(dict))  # method -> seed -> measure -> [values]
resumes = defaultdict(list)  # method -> 0-based episodes where a resumed piece starts
order = []
with open(curves_csv) as f:
    for row in csv.DictReader(f):
        m = row["method"]
        if m not in order:
            order.append(m)
        per_seed = series[m][row["seed"]]
        for k in ("reward", "intrusions", "drift_deg"):
            per_seed.setdefault(k, []).append(float(row[k]))
        if row.get("resumed") == "1":
            resumes[m].append(int(row["episode"]) - 1)

# The paper's Tables VI-VIII: (episode, best 100-episode rolling mean).
PAPER = {
    "rel-fnn": {"reward": (2661, -3.65), "intrusions": (1213, 0.40), "drift_deg": (2825, 12.14)},
    "abs-fnn": {"reward": (2018, -15.10), "intrusions": (2037, 4.85), "drift_deg": (132, 27.66)},
    "rel-transformer": {"reward": (8149, -4.25), "intrusions": (9380, 0.77), "drift_deg": (8231, 12.58)},
    "abs-transformer": {"reward": (1114, -20.73), "intrusions": (1114, 15.52), "drift_deg": (4360, 10.49)},
}
PLAIN = FuncFormatter(lambda v, _: f"{v:g}")


def rolling(v, w):
    """numpy's 'valid' mean: element k is the mean of v[k .. k + w - 1]."""
    if len(v) < w:
        return []
    out, s = [], sum(v[:w])
    out.append(s / w)
    for k in range(1, len(v) - w + 1):
        s += v[k + w - 1] - v[k - 1]
        out.append(s / w)
    return out


def band(method, measure):
    runs = [rolling(s[measure], window) for s in series[method].values() if measure in s]
    runs = [r for r in runs if r]
    if not runs:
        return [], [], [], [], 0
    n = min(len(r) for r in runs)
    rows = [r[:n] for r in runs]
    mean = [sum(col) / len(col) for col in zip(*rows)]
    lo = [min(col) for col in zip(*rows)]
    hi = [max(col) for col in zip(*rows)]
    return list(range(n)), mean, lo, hi, len(rows)


styles = {"no-drift": dict(color="black", linestyle="--"), "random": dict(color="grey", linestyle=":"),
          "mvp": dict(color="tab:brown", linestyle="-.")}


def plot(ax, measure, limit=None):
    """Returns the legend handles of this axis."""
    handles = []
    xmax = 0
    for m in order:
        x, mean, lo, hi, seeds = band(m, measure)
        if not x:
            continue
        if limit is not None:
            k = sum(1 for e in x if e <= limit)
            x, mean, lo, hi = x[:k], mean[:k], lo[:k], hi[:k]
        xmax = max(xmax, x[-1])
        label = m if seeds == 1 else f"{m} ({seeds} seeds)"
        line, = ax.plot(x, mean, label=label, linewidth=1.2, **styles.get(m, {}))
        handles.append(line)
        if seeds > 1:
            ax.fill_between(x, lo, hi, color=line.get_color(), alpha=0.15, linewidth=0)
        for e in resumes.get(m, []):
            if e <= x[-1]:
                ax.axvline(e, color=line.get_color(), linewidth=0.6, alpha=0.6, ymax=0.06)
        if m in PAPER and window == 100:
            ep, best = PAPER[m][measure]
            ax.axhline(best, color=line.get_color(), linestyle=(0, (1, 2)), linewidth=1.0)
            if ep <= x[-1]:
                ax.plot([ep], [best], marker="*", markersize=10, color=line.get_color())
    ax.grid(True, which="both", alpha=0.3)
    ax.set_xlabel(f"episode: first of the {window}-episode window (0-based, as in the tables)")
    return handles


longest = max(len(s["reward"]) for m in series.values() for s in m.values())


def figure(name, measure, ylabel, log=False, zoom=False):
    if zoom and longest > 1500:
        fig, (a, b) = plt.subplots(1, 2, figsize=(12, 5.2), gridspec_kw=dict(width_ratios=[3, 2]))
        axes = [(a, None), (b, 1500)]
        b.set_title("first 1,500 episodes")
    else:
        fig, a = plt.subplots(figsize=(8.5, 5.2))
        axes = [(a, None)]
    handles = []
    for ax, limit in axes:
        h = plot(ax, measure, limit)
        handles = handles or h
        ax.set_ylabel(ylabel)
        if log:
            ax.set_yscale("log")
            ax.yaxis.set_major_locator(LogLocator(base=10))
            ax.yaxis.set_major_formatter(PLAIN)
            ax.yaxis.set_minor_locator(LogLocator(base=10, subs=(2, 3, 5)))
            ax.yaxis.set_minor_formatter(PLAIN)
    extra = []
    if window == 100 and any(m in PAPER for m in order):
        extra.append(Line2D([], [], color="dimgrey", linestyle=(0, (1, 2)), marker="*",
                            label="paper's best (Tables VI-VIII), at its episode when shown"))
    if any(resumes.values()):
        extra.append(Line2D([], [], color="dimgrey", linewidth=0.6, label="run resumed here (tick)"))
    all_h = handles + extra
    fig.legend(handles=all_h, loc="lower center", ncol=min(len(all_h), 4), fontsize=8, frameon=False)
    axes[0][0].set_title(f"{ylabel}: {window}-episode rolling mean")
    rows = (len(all_h) + 3) // 4
    fig.tight_layout(rect=(0, 0.045 * rows + 0.02, 1, 1))
    fig.savefig(f"{out_dir}/{name}", dpi=110)
    plt.close(fig)


figure("fig6_reward.png", "reward", "reward", zoom=True)
figure("fig7_intrusions.png", "intrusions", "intrusions per aircraft", log=True)
figure("fig8_drift.png", "drift_deg", "drift (deg)")
