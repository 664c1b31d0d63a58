"""Sums a LibTorch Chrome trace (sac_bench --profile=...) by operator: self time, calls.

Usage: python3 tests/benchmarks/trace_summary.py /tmp/u.trace [rows]
"""
import collections
import json
import sys


def main():
    events = [e for e in json.load(open(sys.argv[1])) if e.get("ph") == "X"]
    rows = int(sys.argv[2]) if len(sys.argv) > 2 else 25
    # Self time: an event's duration minus the durations of the events directly inside it (per thread).
    by_tid = collections.defaultdict(list)
    for e in events:
        by_tid[e.get("tid")].append(e)
    self_us = collections.Counter()
    calls = collections.Counter()
    for evs in by_tid.values():
        evs.sort(key=lambda e: (e["ts"], -e["dur"]))
        stack = []
        for e in evs:
            while stack and stack[-1]["ts"] + stack[-1]["dur"] <= e["ts"]:
                stack.pop()
            if stack:
                self_us[stack[-1]["name"]] -= e["dur"]
            self_us[e["name"]] += e["dur"]
            calls[e["name"]] += 1
            stack.append(e)
    total = sum(self_us.values())
    print(f"{'operator':<48} {'self ms':>9} {'share':>6} {'calls':>6}")
    for name, us in self_us.most_common(rows):
        print(f"{name[:48]:<48} {us / 1e3:9.2f} {us / total:6.1%} {calls[name]:6d}")
    print(f"{'total':<48} {total / 1e3:9.2f}")


if __name__ == "__main__":
    main()
