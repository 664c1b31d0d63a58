#!/usr/bin/env python3
"""Compares per-scenario rows of a new evaluation with committed ones, field for field.

  compare_rows.py COMMITTED.csv NEW.csv
Every (scenario, policy) row of NEW must be in COMMITTED with the same text in every field
(the policy named 'policy' aside: it is the checkpoint's default name). Prints the count and
exits 1 on the first difference."""
import csv
import sys


def rows(path):
    with open(path, newline="") as f:
        return {(r["scenario"], r["policy"]): r for r in csv.DictReader(f)}


committed, new = rows(sys.argv[1]), rows(sys.argv[2])
same = 0
for key, row in sorted(new.items()):
    if key not in committed:
        sys.exit(f"compare_rows: {key} is not in {sys.argv[1]}")
    if row != committed[key]:
        diff = {k: (committed[key][k], v) for k, v in row.items() if committed[key][k] != v}
        sys.exit(f"compare_rows: {key} differs: {diff}")
    same += 1
print(f"compare_rows: {same} rows equal to {sys.argv[1]}")
