#!/usr/bin/env bash
# docs/results/verify_summary.py fails on a changed row and on a changed summary cell, for the
# committed stress and frontier results (it passes on them as committed).
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
check="$root/docs/results/verify_summary.py"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fail=0
expect() {  # expect RC KIND DIR WHAT
  /usr/bin/python3 "$check" "$2" "$3" > "$tmp/out" 2>&1
  local rc=$?
  if [ "$rc" != "$1" ]; then echo "FAIL: $4: exit $rc, expected $1"; cat "$tmp/out"; fail=1; fi
}
# kind:dir:rows:summary:the rows' LoS rate column:the summary's LoS rate column
for pair in "stress:$root/docs/results/stress/paper:stress_rows.csv:stress_summary.csv:7:3" \
            "frontier:$root/docs/results/frontier:frontier_rows.csv:frontier.csv:6:4"; do
  IFS=: read -r kind dir rows summary col scol <<< "$pair"
  [ -f "$dir/$summary" ] || { echo "skip: no $dir/$summary"; continue; }
  expect 0 "$kind" "$dir" "$kind as committed"
  mkdir -p "$tmp/$kind"
  cp "$dir/$rows" "$dir/$summary" "$tmp/$kind/"
  awk -F, -v c="$col" 'BEGIN{OFS=","} NR==3{$c=$c+0.5} {print}' "$dir/$rows" > "$tmp/$kind/$rows"
  expect 1 "$kind" "$tmp/$kind" "$kind with one row's LoS rate changed"
  cp "$dir/$rows" "$tmp/$kind/"
  awk -F, -v c="$scol" 'BEGIN{OFS=","} NR==2{$c=$c*1.001+1e-3} {print}' "$dir/$summary" \
    > "$tmp/$kind/$summary"
  expect 1 "$kind" "$tmp/$kind" "$kind with one summary cell changed"
done
[ $fail -eq 0 ] && echo "verify_summary: every tamper caught"
exit $fail
