# Plots of `skysep sweep`'s sweep.csv (built into the skysep binary, run with Debian's python3 +
# python3-matplotlib): intrusions and loss-of-separation events per aircraft-hour and per
# pair-hour against the aircraft count (sweep_aircraft.png) and against density
# (sweep_density.png), one line per
# policy with its 95 % interval as error bars; log scales where the values span a decade (an
# interval reaching 0 is then cut at a third of its value, which the Markdown table gives whole).
# usage: python3 - SWEEP_CSV OUT_DIR
import csv
import math
import sys
from collections import OrderedDict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, ScalarFormatter  # noqa: E402

PLAIN = FuncFormatter(lambda v, _: f"{v:g}")

sweep_csv, out_dir = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open(sweep_csv)))

PANELS = [("intrusions", "intrusion time-steps per aircraft per episode"),
          ("los_per_aircraft_hour", "loss-of-separation events per aircraft-hour"),
          ("los_per_pair_hour", "loss-of-separation events per pair-hour")]


def spans_decade(values):
    pos = [v for v in values if v > 0]
    return len(pos) == len(values) and len(pos) > 1 and max(pos) / min(pos) >= 10


MARKERS = "osD^vP"


def style(i):
    """A distinct colour and marker per policy: matplotlib's ten colours, then a new marker."""
    return {"color": f"C{i % 10}", "marker": MARKERS[(i // 10) % len(MARKERS)],
            "linestyle": "-" if i < 10 else "--"}


def plot(kind, xkey, xlabel, path):
    sel = [r for r in rows if r["kind"] == kind]
    if not sel:
        return
    policies = list(OrderedDict.fromkeys(r["policy"] for r in sel))
    fig, axes = plt.subplots(1, len(PANELS), figsize=(6.2 * len(PANELS), 4.6))
    for ax, (key, ylabel) in zip(axes, PANELS):
        all_y = []
        for i, p in enumerate(policies):
            pts = sorted((float(r[xkey]), float(r[key]), float(r[key + "_ci_low"] or r[key]),
                          float(r[key + "_ci_high"] or r[key])) for r in sel if r["policy"] == p)
            x = [q[0] for q in pts]
            y = [q[1] for q in pts]
            # On a log axis an interval reaching 0 is drawn down to 1/3 of the value.
            lo = [max(min(q[1] - q[2], q[1] * 2 / 3), 0) for q in pts]
            hi = [max(q[3] - q[1], 0) for q in pts]
            all_y += y
            ax.errorbar(x, y, yerr=[lo, hi], capsize=3, label=p, **style(i))
        xs = sorted({float(r[xkey]) for r in sel})
        if len(xs) > 1 and xs[-1] / xs[0] >= 8:
            ax.set_xscale("log")
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.set_xticks(xs)
            ax.minorticks_off()
        if spans_decade(all_y):
            ax.set_yscale("log")
            ax.yaxis.set_major_locator(LogLocator(base=10))
            ax.yaxis.set_major_formatter(PLAIN)
            ax.yaxis.set_minor_locator(LogLocator(base=10, subs=(2, 5)))
            ax.yaxis.set_minor_formatter(PLAIN)
        else:
            ax.set_ylim(bottom=0)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 3), fontsize=8,
               frameon=False)
    fig.tight_layout(rect=(0, 0.06 + 0.04 * math.ceil(len(labels) / 3), 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


plot("aircraft", "aircraft", "aircraft per scenario (at the base density)",
     out_dir + "/sweep_aircraft.png")
plot("density", "aircraft_per_10k_km2", "aircraft per 10,000 km$^2$ (at the base count)",
     out_dir + "/sweep_density.png")
