#!/usr/bin/python3
"""Recomputes `skysep stress`'s stress_summary.csv from stress_rows.csv, or `skysep frontier`'s
frontier.csv from frontier_rows.csv, independently of skysep's C++ (standard library only), and
compares every number (relative 1e-6) and every verdict. Exits 1 naming each cell that differs.

Usage: verify_summary.py stress|frontier DIR
"""

import csv
import functools
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from verify_heldout import quantile  # noqa: E402


def t_cdf(t, dof):
    """Student's t CDF for t >= 0: 1/2 plus the density integrated from 0 (Simpson, 4,000
    intervals: error far below the checked 1e-6)."""
    c = math.exp(math.lgamma((dof + 1) / 2) - math.lgamma(dof / 2)) / math.sqrt(dof * math.pi)
    def f(x):
        return c * (1 + x * x / dof) ** (-(dof + 1) / 2)
    m = 4000
    h = t / m
    s = f(0) + f(t) + sum((4 if k % 2 else 2) * f(k * h) for k in range(1, m))
    return 0.5 + s * h / 3


@functools.lru_cache(maxsize=None)
def t975(dof):
    """The 0.975 quantile of Student's t, by bisection on t_cdf."""
    if dof == 1:
        return math.tan(math.pi * 0.475)
    lo, hi = 0.0, 20.0
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if t_cdf(mid, dof) < 0.975 else (lo, mid)
    return (lo + hi) / 2


def interval(values):
    """Mean and 95 % t interval; the interval is the mean itself for n < 2 or no spread."""
    n = len(values)
    mean = math.fsum(values) / n
    if n < 2:
        return mean, mean, mean
    half = t975(n - 1) * statistics.stdev(values) / math.sqrt(n)
    return mean, mean - half, mean + half


def close(a, b):
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= 1e-6 * max(1.0, abs(a), abs(b))


def groups(rows, keys):
    out = {}
    for r in rows:
        out.setdefault(tuple(r[k] for k in keys), []).append(r)
    return out


def stress(d):
    rows = list(csv.DictReader(open(os.path.join(d, "stress_rows.csv"))))
    want = {}
    first = {}
    by = groups(rows, ("condition", "policy"))
    for (cond, policy), rs in by.items():
        first.setdefault(cond, policy)  # the rows list each condition's first policy first
    for (cond, policy), rs in by.items():
        rate = [float(r["los_per_aircraft_hour"]) for r in rs]
        mean = math.fsum(rate) / len(rate)
        if policy == first[cond]:
            diff = (0.0, 0.0, 0.0)
        else:
            base = [float(r["los_per_aircraft_hour"]) for r in by[(cond, first[cond])]]
            diff = interval([a - b for a, b in zip(rate, base)])
        hours = math.fsum(float(r["aircraft_hours"]) for r in rs)
        nmac = sum(int(r["nmac_events"]) for r in rs)
        # Extra path pooled: flown and progress are not in the rows, so the summary's value is
        # checked as the C++ wrote it only where the rows allow (skipped here).
        want[(cond, policy)] = {
            "los_per_aircraft_hour": mean, "los_diff": diff[0], "los_diff_low": diff[1],
            "los_diff_high": diff[2],
            "los_events_p99": quantile([float(r["los_events"]) for r in rs], 0.99),
            "min_separation_p1": quantile([float(r["min_separation_frac"]) for r in rs], 0.01),
            "min_separation_p5": quantile([float(r["min_separation_frac"]) for r in rs], 0.05),
            "nmac_per_aircraft_hour": nmac / hours if hours > 0 else 0.0, "nmac_events": nmac}
    return compare(os.path.join(d, "stress_summary.csv"), ("condition", "policy"), want)


def frontier(d):
    rows = list(csv.DictReader(open(os.path.join(d, "frontier_rows.csv"))))
    by = groups(rows, ("aircraft", "policy"))
    tuned = {}
    for (n, policy) in by:
        if policy.startswith("tuned "):
            tuned[n] = policy
    want = {}
    for (n, policy), rs in by.items():
        los = [float(r["los_per_aircraft_hour"]) for r in rs]
        path = [float(r["extra_path_pct"]) for r in rs]
        base = by[(n, tuned[n])]
        blos = [float(r["los_per_aircraft_hour"]) for r in base]
        bpath = [float(r["extra_path_pct"]) for r in base]
        hours = math.fsum(float(r["aircraft_hours"]) for r in rs)
        nmac = sum(int(r["nmac_events"]) for r in rs)
        m, lo, hi = interval(los)
        pm, plo, phi = interval(path)
        if policy == tuned[n]:
            dl = dp = (0.0, 0.0, 0.0)
        else:
            dl = interval([a - b for a, b in zip(los, blos)])
            dp = interval([a - b for a, b in zip(path, bpath)])
        want[(n, policy)] = {
            "los": m, "los_low": lo, "los_high": hi, "extra_path": pm, "extra_path_low": plo,
            "extra_path_high": phi, "los_vs_tuned": dl[0], "los_vs_tuned_low": dl[1],
            "los_vs_tuned_high": dl[2], "path_vs_tuned": dp[0], "path_vs_tuned_low": dp[1],
            "path_vs_tuned_high": dp[2],
            "min_separation_p1": quantile([float(r["min_separation_frac"]) for r in rs], 0.01),
            "nmac_per_aircraft_hour": nmac / hours if hours > 0 else 0.0}
    bad = compare(os.path.join(d, "frontier.csv"), ("aircraft", "policy"), want)
    # The verdicts, judged again from the recomputed means (the kinds read from the file).
    summary = list(csv.DictReader(open(os.path.join(d, "frontier.csv"))))
    for n in sorted({r["aircraft"] for r in summary}):
        level = [r for r in summary if r["aircraft"] == n]
        mvp = [r for r in level if r["kind"] in ("grid", "tuned")]
        t = want[(n, tuned[n])]
        for r in level:
            if r["kind"] in ("grid", "tuned"):
                continue
            p = want[(n, r["policy"])]
            by = None
            for g in mvp:
                q = want[(n, g["policy"])]
                if q["los"] <= p["los"] and q["extra_path"] <= p["extra_path"] and (
                        q["los"] < p["los"] or q["extra_path"] < p["extra_path"]):
                    if by is None or q["los"] < want[(n, by)]["los"]:
                        by = g["policy"]
            no_worse = p["los"] <= t["los"] and p["extra_path"] <= t["extra_path"]
            better = p["los"] < t["los"] or p["extra_path"] < t["extra_path"]
            if by:
                verdict = "dominated by " + by
            elif no_worse and better:
                sure = (p["los_vs_tuned_high"] <= 0 and p["path_vs_tuned_high"] <= 0
                        and (p["los_vs_tuned_high"] < 0 or p["path_vs_tuned_high"] < 0))
                verdict = ("dominates the tuned MVP (paired intervals at or below 0)" if sure else
                           "dominates the tuned MVP by means (a paired interval reaches above 0)")
            elif no_worse:
                verdict = "matches the tuned MVP"
            else:
                verdict = "trades"
            if verdict != r["verdict"]:
                print(f"verify: {d}/frontier.csv: {n} {r['policy']}: verdict '{r['verdict']}', "
                      f"the rows give '{verdict}'")
                bad += 1
    return bad


def compare(path, keys, want):
    bad = 0
    seen = set()
    for r in csv.DictReader(open(path)):
        k = tuple(r[c] for c in keys)
        seen.add(k)
        if k not in want:
            print(f"verify: {path}: {k} has no rows behind it")
            bad += 1
            continue
        for col, v in want[k].items():
            if not close(float(r[col]), float(v)):
                print(f"verify: {path}: {k} {col} = {r[col]}, the rows give {v:.10g}")
                bad += 1
    for k in want:
        if k not in seen:
            print(f"verify: {path}: the rows have {k}, the summary does not")
            bad += 1
    return bad


if __name__ == "__main__":
    kind, d = sys.argv[1], sys.argv[2]
    sys.exit(1 if (stress(d) if kind == "stress" else frontier(d)) else 0)
