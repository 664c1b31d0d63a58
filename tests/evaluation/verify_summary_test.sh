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
# verify_claims.py: the quoted figures of claims.csv, on a copy of the files it names.
claims="$root/docs/results/claims.csv"
copy="$tmp/claims"
(cd "$root" && tail -n +2 docs/results/claims.csv | /usr/bin/python3 -c '
import csv, sys
for r in csv.reader(sys.stdin):
    print(r[0]); print(r[2])' | sort -u) | while read -r f; do
  mkdir -p "$copy/$(dirname "$f")" && cp "$root/$f" "$copy/$f"
done
check_claims() { /usr/bin/python3 "$root/docs/results/verify_claims.py" "$claims" "$copy" > "$tmp/out" 2>&1; }
check_claims || { echo "FAIL: claims as committed"; cat "$tmp/out"; fail=1; }
doc=docs/results/frontier/README.md
cp "$copy/$doc" "$tmp/doc.bak"
sed -i 's/-0.144 \[-0.217, -0.071\]/-0.145 [-0.217, -0.071]/' "$copy/$doc"
check_claims && { echo "FAIL: a changed quoted number in $doc passed"; fail=1; }
cp "$tmp/doc.bak" "$copy/$doc"
src=docs/results/frontier/frontier.csv
awk -F, 'BEGIN{OFS=","} $1=="20" && $2=="rel-fnn-s1"{$10=$10-0.01} {print}' "$root/$src" > "$copy/$src"
check_claims && { echo "FAIL: a changed cell of $src passed"; fail=1; }
[ $fail -eq 0 ] && echo "verify_summary: every tamper caught"
exit $fail
