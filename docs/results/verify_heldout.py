#!/usr/bin/python3
"""Recomputes an `eval` table (heldout.txt) from its per-scenario rows (heldout_scenarios.csv).

Usage: verify_heldout.py TABLE.txt SCENARIOS.csv
Every "mean over scenarios" cell, the min-separation quantiles and every paired difference
with its 95 % t interval are recomputed here, independently of skysep's C++ (standard library
only), and compared with the table at its printed precision. Exits 1 naming each cell that
differs.
"""

import csv
import math
import statistics
import sys

LABELS = {  # eval's row labels -> the CSV's columns
    "reward": "reward", "intrusions": "intrusions", "drift_deg": "drift_deg",
    "LoS / ac-hour": "los_per_aircraft_hour", "min sep (x S)": "min_separation_frac",
    "no-intrusion share": "intrusion_free_share", "extra path %": "extra_path_pct",
    "|dpsi| deg/step": "heading_change_deg", "|dv| m/s/step": "speed_change_mps",
}


def t975(dof):
    """The 0.975 quantile of Student's t (Cornish-Fisher from the normal's; error < 1e-6 for
    dof >= 30, far below the tables' 4 decimals)."""
    if dof < 30:
        raise SystemExit(f"verify: {dof} degrees of freedom: this check needs at least 30")
    z = 1.959963984540054
    g1 = (z ** 3 + z) / 4
    g2 = (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96
    g3 = (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384
    return z + g1 / dof + g2 / dof ** 2 + g3 / dof ** 3


def interval(values):
    n = len(values)
    mean = statistics.fmean(values)
    half = t975(n - 1) * statistics.stdev(values) / math.sqrt(n) if n > 1 else 0.0
    return mean, mean - half, mean + half


def quantile(values, q):
    v = sorted(values)
    pos = q * (len(v) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (pos - lo) * (v[hi] - v[lo])


def printed(x):
    return 0.0 if abs(x) < 5e-5 else x   # eval prints rounding noise as 0


def main(table_path, rows_path):
    lines = open(table_path).read().splitlines()
    names = [l.split(" = ", 1)[1] for l in lines if l.startswith("P") and " = " in l]
    rows = {}
    with open(rows_path) as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["policy"], []).append(r)
    missing = [n for n in names if n not in rows]
    if missing:
        raise SystemExit(f"verify: {rows_path} has no rows for {missing}")
    series = {n: {c: [float(r[c]) for r in sorted(rows[n], key=lambda r: int(r["scenario"]))]
                  for c in LABELS.values()} for n in names}
    bad, checked = [], 0
    paired = False
    for line in lines:
        if line.startswith("paired differences"):
            paired = True
            continue
        label = next((l for l in sorted(LABELS, key=len, reverse=True) if line.startswith(l)), None)
        quant = line.startswith("min sep p5") or line.startswith("min sep median")
        if quant and not paired:
            q = 0.05 if "p5" in line else 0.5
            cells = line.split()[-len(names):]
            for n, cell in zip(names, cells):
                want = quantile(series[n]["min_separation_frac"], q)
                checked += 1
                if abs(float(cell) - printed(want)) > 6e-5:
                    bad.append(f"{line.split('  ')[0]} of {n}: table {cell}, rows {want:.4f}")
            continue
        if label is None:
            continue
        col = LABELS[label]
        rest = line[len(label):]
        if not paired:
            cells = rest.split()
            if len(cells) != len(names):
                continue
            for n, cell in zip(names, cells):
                want = statistics.fmean(series[n][col])
                checked += 1
                if abs(float(cell) - printed(want)) > 6e-5:
                    bad.append(f"{label} of {n}: table {cell}, rows {want:.4f}")
        else:
            cells = rest.replace("[", " ").replace("]", " ").replace(",", " ").split()
            for k, n in enumerate(names[1:]):
                got = [float(c) for c in cells[3 * k:3 * k + 3]]
                d = [a - b for a, b in zip(series[n][col], series[names[0]][col])]
                want = interval(d)
                for g, w in zip(got, want):
                    checked += 1
                    if abs(g - printed(w)) > 6e-5:
                        bad.append(f"{label}, {n} - {names[0]}: table {got}, rows "
                                   f"[{want[0]:+.4f} {want[1]:+.4f} {want[2]:+.4f}]")
                        break
    if checked == 0:
        raise SystemExit(f"verify: no cell of {table_path} was recognised")
    for b in bad:
        print(f"verify: {table_path}: {b}")
    print(f"verify: {table_path}: {checked} cells recomputed from {rows_path}, "
          f"{len(bad)} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2]))
