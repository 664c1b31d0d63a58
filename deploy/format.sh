#!/usr/bin/env bash
# The tree's C++ format (.clang-format, with Debian 12's clang-format-14).
#   deploy/format.sh          check: lists the files that differ and fails (CI runs this)
#   deploy/format.sh --fix    rewrites them in place
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
mode="${1:---check}"
case "$mode" in --check | --fix) ;; *) echo "format: unknown argument '$mode' (--check or --fix)" >&2; exit 2 ;; esac
command -v clang-format-14 > /dev/null ||
  { echo "format: clang-format-14 is not installed (deploy/install-deps.sh --test)" >&2; exit 1; }
mapfile -t files < <(git ls-files '*.cc' '*.h')
if [ "$mode" = --fix ]; then
  clang-format-14 -i "${files[@]}"
  echo "format: ${#files[@]} files formatted"
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  clang-format-14 "$f" | cmp -s - "$f" || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "format: ${#bad[@]} of ${#files[@]} files differ from .clang-format:" >&2
  printf '  %s\n' "${bad[@]}" >&2
  echo "format: run deploy/format.sh --fix (and commit the result on its own)" >&2
  exit 1
fi
echo "format: all ${#files[@]} files follow .clang-format"
