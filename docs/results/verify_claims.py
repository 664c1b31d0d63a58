#!/usr/bin/python3
"""Checks every figure listed in claims.csv: the quoted text must appear in its document, and
must be what its source table's row gives, formatted as the claim says. A changed number in a
README, or a changed cell in the table behind it, fails the check.

claims.csv: doc,quoted,source,row,format
  row:    KEY=VALUE;KEY=VALUE selecting one row of the source CSV
  format: a Python format string over that row's columns (numbers as floats), e.g.
          "{los_vs_tuned:+.3f} [{los_vs_tuned_low:+.3f}, {los_vs_tuned_high:+.3f}]"
Usage: verify_claims.py [CLAIMS_CSV [ROOT]]  (paths relative to ROOT, default: the current
directory, the repository root)
"""

import csv
import re
import sys

NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?")


def same(quoted, got):
    """Equal text, and each number within half a unit of its last printed digit of the table's
    (the tables keep 8 significant digits, so a figure printed from the full value may round
    the other way at an exact half): a changed digit fails."""
    if NUMBER.sub("#", quoted) != NUMBER.sub("#", got):
        return False
    a, b = NUMBER.findall(quoted), NUMBER.findall(got)
    for x, y in zip(a, b):
        decimals = len(x.split(".")[1]) if "." in x else 0
        if abs(float(x) - float(y)) > 0.5 * 10 ** -decimals + 1e-8 * max(1.0, abs(float(y))):
            return False
    return len(a) == len(b)


def value(v):
    try:
        return float(v)
    except ValueError:
        return v


def main(path, root="."):
    bad = 0
    docs, tables = {}, {}
    claims = list(csv.DictReader(open(path)))
    for c in claims:
        doc = docs.setdefault(c["doc"], " ".join(open(f"{root}/{c['doc']}").read().split()))
        if " ".join(c["quoted"].split()) not in doc:
            print(f"verify: {c['doc']} no longer says '{c['quoted']}' ({path})")
            bad += 1
        rows = tables.setdefault(c["source"],
                                 list(csv.DictReader(open(f"{root}/{c['source']}"))))
        want = dict(kv.split("=", 1) for kv in c["row"].split(";"))
        match = [r for r in rows if all(r.get(k) == v for k, v in want.items())]
        if len(match) != 1:
            print(f"verify: {c['source']}: {len(match)} rows match {c['row']}, not 1")
            bad += 1
            continue
        row = {k: value(v) for k, v in match[0].items()}
        got = c["format"].format(**row)
        # The table's value unrounded, to compare within half a printed unit.
        precise = re.sub(r"\.(\d+)f", ".12f", c["format"]).format(**row)
        if not same(c["quoted"], precise):
            print(f"verify: {c['doc']} says '{c['quoted']}', {c['source']} ({c['row']}) gives "
                  f"'{got}'")
            bad += 1
    print(f"verify_claims: {len(claims)} quoted figures, "
          f"{'all as their tables give' if not bad else f'{bad} differ'}")
    return bad


if __name__ == "__main__":
    args = sys.argv[1:] + ["docs/results/claims.csv", "."][len(sys.argv) - 1:]
    sys.exit(1 if main(args[0], args[1]) else 0)
