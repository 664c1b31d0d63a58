# The figures of `skysep frontier` (built into the skysep binary, run with Debian's python3 +
# python3-matplotlib): per aircraft count, LoS events per aircraft-hour against extra path.
# MVP's grid as grey points with its non-dominated ones joined (the frontier), the tuned MVP
# and the authors' MVP marked, each policy as a point with its 95 % intervals.
# usage: python3 - FRONTIER_CSV OUT_DIR
import csv
import sys
from collections import OrderedDict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

frontier_csv, out_dir = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(open(frontier_csv)))
counts = list(OrderedDict.fromkeys(r["aircraft"] for r in rows))


def f(r, k):
    return float(r[k])


for n in counts:
    level = [r for r in rows if r["aircraft"] == n]
    fig, ax = plt.subplots(figsize=(8, 6))
    mvp = [r for r in level if r["kind"] in ("grid", "tuned")]
    ax.scatter([f(r, "extra_path") for r in mvp], [f(r, "los") for r in mvp], s=14,
               color="0.65", label="MVP grid (look-ahead x margin)", zorder=2)
    front = [r for r in mvp if not any(
        f(q, "los") <= f(r, "los") and f(q, "extra_path") <= f(r, "extra_path")
        and (f(q, "los") < f(r, "los") or f(q, "extra_path") < f(r, "extra_path")) for q in mvp)]
    front.sort(key=lambda r: f(r, "extra_path"))
    ax.plot([f(r, "extra_path") for r in front], [f(r, "los") for r in front], color="0.4",
            lw=1, label="MVP frontier", zorder=2)
    for r in level:
        if r["kind"] == "grid":
            continue
        marker = {"tuned": "*", "authors": "s"}.get(r["kind"], "o")
        x, y = f(r, "extra_path"), f(r, "los")
        ax.errorbar(x, y, xerr=[[x - f(r, "extra_path_low")], [f(r, "extra_path_high") - x]],
                    yerr=[[y - f(r, "los_low")], [f(r, "los_high") - y]], fmt=marker, ms=8,
                    capsize=3, label=r["policy"], zorder=3)
    ax.set_xlabel("extra path (%)")
    ax.set_ylabel("loss-of-separation events per aircraft-hour")
    ax.set_title(f"safety against efficiency at {n} aircraft (lower left is better)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(f"{out_dir}/frontier_N{n}.png", dpi=110)
    plt.close(fig)
