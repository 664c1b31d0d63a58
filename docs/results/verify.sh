#!/usr/bin/env bash
# Recomputes the committed result tables from the committed files behind them and fails on any
# difference (ctest runs it: label `results`):
# - every results folder with runs/ and tables.md: `skysep report` on its runs/ (the episode
#   logs) must give its tables.md, report.md and curves.csv byte for byte;
# - every eval table (heldout.txt, heldout/heldout.md) with its per-scenario rows beside it
#   (heldout_scenarios.csv): every mean, quantile and paired interval recomputed by
#   verify_heldout.py, independently of skysep's C++;
# - every paired table (paired_*.txt) beside such rows: variants/paired.py again;
# - the BlueSky cross-check (docs/results/bluesky): scenarios, skysep's rows and the table;
# - every stress_summary.csv and frontier.csv recomputed from its rows by verify_summary.py;
# - every figure listed in claims.csv quoted as its table gives (verify_claims.py).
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
# The BlueSky cross-check: its scenarios re-exported byte for byte, the reference policies' rows
# re-flown (the trained policy's depend on the CPU's float kernels: run.sh re-flies them), the
# table re-paired from the committed rows (BlueSky's rows are not re-flown: run.sh does that).
bsk=docs/results/bluesky
if [ -f "$bsk/table.md" ]; then
  checked=$((checked + 1))
  if "$skysep" scenarios export --seed 1000 --episodes 100 --out "$tmp/scn" --log-level warn > "$tmp/scn.log" 2>&1 &&
    (cd "$tmp/scn" && sha256sum scenario-*.scn) | cmp -s - "$bsk/scenarios.sha256"; then
    for rows in skysep_rows.csv skysep_bank25_rows.csv; do
      bank=""; [ "$rows" = skysep_bank25_rows.csv ] && bank="--set env.max_bank_deg=25"
      # shellcheck disable=SC2086
      "$skysep" eval --scenarios "$tmp/scn" --policy no-drift,mvp:bluesky $bank \
        --scenarios-csv "$tmp/$rows" --log-level warn > /dev/null 2>&1 ||
        { echo "verify: $bsk: skysep eval for $rows failed"; fail=1; }
      grep -v ',rel-fnn-' "$bsk/$rows" | cmp -s - "$tmp/$rows" ||
        { echo "verify: $bsk/$rows: the reference policies' rows differ from what skysep flies now"; fail=1; }
    done
  else
    echo "verify: $bsk: the exported scenarios differ from scenarios.sha256"; cat "$tmp/scn.log"; fail=1
  fi
  /usr/bin/python3 "$bsk/make_table.py" "$bsk" | cmp -s - "$bsk/table.md" ||
    { echo "verify: $bsk/table.md differs from what make_table.py gives from the rows"; fail=1; }
fi
while IFS= read -r summary; do
  checked=$((checked + 1))
  /usr/bin/python3 docs/results/verify_summary.py stress "$(dirname "$summary")" || fail=1
done < <(find docs/results -name stress_summary.csv | sort)
while IFS= read -r summary; do
  checked=$((checked + 1))
  /usr/bin/python3 docs/results/verify_summary.py frontier "$(dirname "$summary")" || fail=1
done < <(find docs/results -name frontier.csv | sort)
checked=$((checked + 1))
/usr/bin/python3 docs/results/verify_claims.py docs/results/claims.csv . || fail=1
echo "verify: $checked tables checked, $([ $fail -eq 0 ] && echo "all equal" || echo "DIFFERENCES above")"
exit $fail
