"""The relative FNN of the reduced protocol trained in fp32 and in bf16, side by side.

Usage (from the repository root):
  /usr/bin/python3 docs/results/reduced-1000-bf16/plot.py   # Debian's python3-matplotlib
Reads docs/results/reduced-1000/runs/rel-fnn-s1/episodes.csv (fp32) and
docs/results/reduced-1000-bf16/runs/rel-fnn-s1/episodes.csv (bf16); writes rel-fnn-fp32-vs-bf16.png
beside this script and prints the best 100-episode averages (the report's convention: window k
covers logged episodes k+1 ... k+100, its 0-based start k is printed).
"""
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
RUNS = {
    "fp32 (docs/results/reduced-1000)": os.path.join(HERE, "..", "reduced-1000", "runs", "rel-fnn-s1", "episodes.csv"),
    "bf16 (this directory)": os.path.join(HERE, "runs", "rel-fnn-s1", "episodes.csv"),
}
MEASURES = [("reward", "reward", max), ("intrusions", "intrusion time-steps per aircraft", min),
            ("drift_deg", "drift (degrees)", min)]
WINDOW = 100


def rolling(v, w):
    out, s = [], 0.0
    for i, x in enumerate(v):
        s += x
        if i >= w:
            s -= v[i - w]
        if i >= w - 1:
            out.append(s / w)
    return out


def main():
    data = {}
    for label, path in RUNS.items():
        with open(path) as f:
            rows = list(csv.DictReader(f))
        data[label] = {m: [float(r[m]) for r in rows] for m, _, _ in MEASURES}
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, (m, title, best) in zip(axes, MEASURES):
        for label, series in data.items():
            r = rolling(series[m], WINDOW)
            ax.plot(range(WINDOW, WINDOW + len(r)), r, label=label)
            b = best(r)
            print(f"{label}: best {m} {b:.4f} (window start {r.index(b)}), last window {r[-1]:.4f}")
        if m == "intrusions":
            ax.set_yscale("log")
        ax.set_title(title)
        ax.set_xlabel(f"episode (end of the trailing {WINDOW}-episode window)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower right")
    fig.suptitle("rel-fnn, reduced protocol, seed 1: trailing 100-episode means, fp32 against bf16")
    fig.tight_layout()
    out = os.path.join(HERE, "rel-fnn-fp32-vs-bf16.png")
    fig.savefig(out, dpi=110)
    print("wrote", out)


if __name__ == "__main__":
    main()
