#!/usr/bin/env python3
"""The cross-check table: each policy in skysep against the same policy in BlueSky, paired
scenario by scenario (the rows of `skysep eval --scenarios-csv` and integrations/bluesky/fly.py).

    make_table.py DIR > DIR/table.md

DIR holds skysep_rows.csv and bluesky_off.csv, bluesky_mvp.csv, bluesky_rel_fnn.csv (and the
diagnostic bluesky_mvp_cap.csv: fly.py --mvp-speed-cap 200,250).
"""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from verify_heldout import t975  # noqa: E402  (Student's t, the same as the held-out checks)

PAIRS = [  # (row, skysep policy, BlueSky file)
    ("no resolution: skysep `no-drift` / BlueSky `RESO OFF`", "no-drift", "bluesky_off.csv"),
    ("MVP: skysep `mvp:bluesky` / BlueSky `RESO MVP`", "mvp:bluesky", "bluesky_mvp.csv"),
    ("trained rel-fnn-s1: skysep / BlueSky + SKYSEP plugin", "rel-fnn-s1",
     "bluesky_rel_fnn.csv"),
    ("rel-fnn-bank25-s1, trained with BlueSky's turn rate: skysep / BlueSky + plugin",
     "rel-fnn-bank25-s1", "bluesky_rel_fnn_bank25.csv"),
    ("diagnostic: BlueSky `RESO MVP` with its speed cap at [200, 250] m/s", "mvp:bluesky",
     "bluesky_mvp_cap.csv"),
]
MEASURES = [("los_per_aircraft_hour", "LoS events / aircraft-hour", 3),
            ("min_separation_m", "min separation, m", 0),
            ("extra_path_pct", "extra path, %", 2),
            ("heading_change_deg", "heading change, deg/step", 2)]


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def paired(a, b):
    """Mean of b - a with its 95 % t interval."""
    d = [y - x for x, y in zip(a, b)]
    n = len(d)
    mean = sum(d) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in d) / (n - 1))
    h = t975(n - 1) * sd / math.sqrt(n)
    return mean, mean - h, mean + h


def fmt(v, digits):
    return f"{v:,.{digits}f}"


def main(d):
    table(d, "skysep_rows.csv", notes=True)
    bank = os.path.join(d, "skysep_bank25_rows.csv")
    if os.path.exists(bank):
        print()
        print("With BlueSky's turn rate in skysep (`--set env.max_bank_deg=25`: at most "
              "g tan(25 deg) / v per second, as BlueSky turns), against the same BlueSky rows:")
        print()
        table(d, "skysep_bank25_rows.csv", notes=False)
    inside(d)


INSIDE = [  # (what, BlueSky file, against BlueSky file): paired within BlueSky
    ("rel-fnn-bank25-s1 - BlueSky's MVP", "bluesky_rel_fnn_bank25.csv", "bluesky_mvp.csv"),
    ("rel-fnn-bank25-s1 - rel-fnn-s1", "bluesky_rel_fnn_bank25.csv", "bluesky_rel_fnn.csv"),
    ("rel-fnn-s1 - BlueSky's MVP", "bluesky_rel_fnn.csv", "bluesky_mvp.csv"),
    ("rel-fnn-bank25-s1 - BlueSky's MVP without its speed cap", "bluesky_rel_fnn_bank25.csv",
     "bluesky_mvp_cap.csv"),
]


def inside(d):
    lines = []
    for what, f, g in INSIDE:
        if not (os.path.exists(os.path.join(d, f)) and os.path.exists(os.path.join(d, g))):
            continue
        a = [float(r["los_per_aircraft_hour"]) for r in read(os.path.join(d, g))]
        b = [float(r["los_per_aircraft_hour"]) for r in read(os.path.join(d, f))]
        m, lo, hi = paired(a, b)
        lines.append(f"| {what} | {m:+.3f} [{lo:+.3f}, {hi:+.3f}] |")
    if lines:
        print()
        print("Within BlueSky, LoS events per aircraft-hour, paired over the same scenarios:")
        print()
        print("| difference | mean (95 % paired t) |")
        print("|---|---|")
        print("\n".join(lines))


def table(d, rows_file, notes):
    ours = read(os.path.join(d, rows_file))
    print("| policy | measure | skysep | BlueSky | BlueSky - skysep (95 % paired t) | relative |")
    print("|---|---|---|---|---|---|")
    said = []
    for label, policy, fname in PAIRS:
        path = os.path.join(d, fname)
        if not os.path.exists(path):
            said.append(f"- {label}: {fname} not run yet")
            continue
        a_rows = [r for r in ours if r["policy"] == policy]
        b_rows = read(path)
        if len(a_rows) != len(b_rows):
            raise SystemExit(f"{policy}: {len(a_rows)} skysep rows, {len(b_rows)} in {fname}")
        for k, (x, y) in enumerate(zip(a_rows, b_rows)):
            if int(x["scenario"]) != int(y["scenario"]) or int(x["aircraft"]) != int(y["aircraft"]):
                raise SystemExit(f"{fname} row {k}: not the scenario of skysep's row {k}")
        for key, name, digits in MEASURES:
            a = [float(r[key]) for r in a_rows]
            b = [float(r[key]) for r in b_rows]
            ma, mb = sum(a) / len(a), sum(b) / len(b)
            m, lo, hi = paired(a, b)
            rel = f"{100 * (mb - ma) / ma:+.1f} %" if abs(ma) > 1e-6 else "-"
            print(f"| {label} | {name} | {fmt(ma, digits)} | {fmt(mb, digits)} | "
                  f"{m:+,.{digits}f} [{lo:+,.{digits}f}, {hi:+,.{digits}f}] | {rel} |")
        equal = sum(int(x["los_events"]) == int(y["los_events"]) for x, y in zip(a_rows, b_rows))
        own = sum(int(y["bluesky_los_events"]) for y in b_rows)
        sampled = sum(int(y["los_events"]) for y in b_rows)
        said.append(f"- {label}: LoS events equal in {equal} of {len(a_rows)} scenarios; "
                     f"BlueSky's own count (every 1 s detection) {own} against {sampled} "
                     "at skysep's 5 s samples")
    if notes:
        print()
        print(f"{len(ours) // max(1, len({r['policy'] for r in ours}))} scenarios per policy.")
        print()
        print("\n".join(said))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__)))
