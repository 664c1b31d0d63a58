#!/usr/bin/env python3
"""Paired differences of every policy against one, from an eval's per-scenario rows.

  paired.py ROWS.csv BASELINE > TABLE.txt

ROWS.csv: `skysep eval --scenarios-csv` output (one row per scenario and policy). For each other
policy, the mean over scenarios of (policy - BASELINE) with a 95 % paired t interval, for the
held-out reward, LoS events per aircraft-hour and intrusion steps. Standard library only.
"""
import collections
import csv
import math
import sys

# Two-sided 95 % Student t quantiles; beyond 120 degrees of freedom the normal one.
T95 = {1: 12.706, 2: 4.303, 5: 2.571, 10: 2.228, 20: 2.086, 30: 2.042, 60: 2.000, 120: 1.980}


def t95(df):
    return next((T95[k] for k in sorted(T95) if df <= k), 1.960)


def main():
    path, base = sys.argv[1], sys.argv[2]
    rows = collections.defaultdict(dict)
    for r in csv.DictReader(open(path)):
        rows[r["policy"]][int(r["scenario"])] = r
    if base not in rows:
        sys.exit(f"paired.py: no policy '{base}' in {path} (policies: {', '.join(rows)})")
    metrics = ["reward", "los_per_aircraft_hour", "intrusions"]
    print(f"paired against {base}: mean over scenarios of (policy - {base}), 95 % paired t interval")
    print(f"{'policy':30s}" + "".join(f"{m:>34s}" for m in metrics))
    for p, by in rows.items():
        if p == base:
            continue
        if set(by) != set(rows[base]):
            sys.exit(f"paired.py: '{p}' and '{base}' were not flown on the same scenarios")
        cells = []
        for m in metrics:
            d = [float(by[s][m]) - float(rows[base][s][m]) for s in sorted(by)]
            n = len(d)
            mu = sum(d) / n
            sd = math.sqrt(sum((x - mu) ** 2 for x in d) / (n - 1))
            h = t95(n - 1) * sd / math.sqrt(n)
            cells.append(f"{mu:+.3f} [{mu - h:+.3f}, {mu + h:+.3f}]")
        print(f"{p:30s}" + "".join(f"{c:>34s}" for c in cells))


if __name__ == "__main__":
    main()
