#!/usr/bin/env python3
"""LoS events per aircraft-hour against N, every seed of each method in one cell, from a sweep.

  seeds_table.py SWEEP.csv [METRIC]

SWEEP.csv: `skysep sweep` output (its `aircraft` rows); policies named METHOD-sSEED (or a bare
name, a column of its own). METRIC: a column of the CSV (default los_per_aircraft_hour). Prints
a markdown table: one row per N, one column per method, the seeds' means "s1 / s2 / s3".
Standard library only.
"""
import collections
import csv
import re
import sys


def main():
    path = sys.argv[1]
    metric = sys.argv[2] if len(sys.argv) > 2 else "los_per_aircraft_hour"
    cells = collections.defaultdict(dict)  # (N, method) -> seed -> value
    methods = []
    for r in csv.DictReader(open(path)):
        if r["kind"] != "aircraft":
            continue
        m = re.fullmatch(r"(.*)-s(\d+)", r["policy"])
        method, seed = (m.group(1), int(m.group(2))) if m else (r["policy"], 0)
        if method not in methods:
            methods.append(method)
        cells[(int(r["aircraft"]), method)][seed] = float(r[metric])
    ns = sorted({n for n, _ in cells})
    print("| N | " + " | ".join(methods) + " |")
    print("| --- |" + " --- |" * len(methods))
    for n in ns:
        row = []
        for method in methods:
            seeds = cells.get((n, method), {})
            row.append(" / ".join(f"{seeds[s]:.2f}" for s in sorted(seeds)) or "-")
        print(f"| {n:,} | " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
