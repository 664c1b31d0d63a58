#!/usr/bin/env bash
# Recomputes the committed result tables from the committed files behind them and fails on any
# difference (ctest runs it: label `results`):
# - every results folder with runs/ and tables.md: `skysep report` on its runs/ (the episode
#   logs) must give its tables.md, report.md and curves.csv byte for byte;
# - every eval table (heldout.txt, heldout/heldout.md) with its per-scenario rows beside it
#   (heldout_scenarios.csv): every mean, quantile and paired interval recomputed by
#   verify_heldout.py, independently of skysep's C++;
# - every paired table (paired_*.txt) beside such rows: variants/paired.py again.
#   docs/results/verify.sh [SKYSEP_BINARY=build/skysep]
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
skysep="${1:-$root/build/skysep}"
cd "$root"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fail=0
checked=0
while IFS= read -r tables; do
  d="$(dirname "$tables")"
  [ -d "$d/runs" ] || continue
  out="$tmp/$(echo "$d" | tr / _)"
  if ! "$skysep" report "$d/runs" --out "$out" --log-level warn > "$out.log" 2>&1; then
    echo "verify: $d: skysep report failed:"; cat "$out.log"; fail=1; continue
  fi
  for f in tables.md report.md curves.csv; do
    [ -f "$d/$f" ] || continue
    checked=$((checked + 1))
    if ! cmp -s "$d/$f" "$out/$f"; then
      echo "verify: $d/$f differs from what its runs give:"; diff "$d/$f" "$out/$f" | head -20; fail=1
    fi
  done
done < <(find docs/results -name tables.md | sort)
while IFS= read -r rows; do
  d="$(dirname "$rows")"
  for table in "$d/heldout.txt" "$d/heldout.md"; do
    [ -f "$table" ] || continue
    checked=$((checked + 1))
    /usr/bin/python3 docs/results/verify_heldout.py "$table" "$rows" || fail=1
  done
  for table in "$d"/paired_*.txt; do
    [ -f "$table" ] || continue
    checked=$((checked + 1))
    # The first line names the baseline: "paired against POLICY: ...".
    base="$(head -n 1 "$table" | sed -n 's/^paired against \([^ ]*\): .*/\1/p')"
    if ! /usr/bin/python3 docs/results/variants/paired.py "$rows" "$base" | cmp -s - "$table"; then
      echo "verify: $table differs from what variants/paired.py gives from $rows"; fail=1
    fi
  done
done < <(find docs/results -name heldout_scenarios.csv | sort)
echo "verify: $checked tables checked, $([ $fail -eq 0 ] && echo "all equal" || echo "DIFFERENCES above")"
exit $fail
