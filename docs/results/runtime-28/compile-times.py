#!/usr/bin/env python3
"""Summarises a compile-times.sh log: units, CPU seconds, the span from the first compile's
start to the last one's end, the time with a single compile running, the heaviest units.
   compile-times.py LOG [N]"""
import sys

rows = []
for line in open(sys.argv[1]):
    start, end, cpu, out = line.split()
    rows.append((float(start), float(end), float(cpu), out))
top = int(sys.argv[2]) if len(sys.argv) > 2 else 10
t0, t1 = min(r[0] for r in rows), max(r[1] for r in rows)
events = sorted([(r[0], 1) for r in rows] + [(r[1], -1) for r in rows])
running, last, single = 0, events[0][0], 0.0
for t, d in events:
    if running == 1:
        single += t - last
    running += d
    last = t
print(f"{len(rows)} units, {sum(r[2] for r in rows):.1f} CPU-s, {t1 - t0:.1f} s span, "
      f"{single:.1f} s with a single compile running")
for r in sorted(rows, key=lambda r: -r[2])[:top]:
    print(f"{r[2]:6.1f} {r[3]}")
