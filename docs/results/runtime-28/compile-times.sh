#!/usr/bin/env bash
# A CMAKE_CXX_COMPILER_LAUNCHER that runs the compile and appends "START END CPU_S OUTPUT" to
# $COMPILE_TIMES_LOG (default /tmp/compile-times.log); compile-times.py summarises the log.
log="${COMPILE_TIMES_LOG:-/tmp/compile-times.log}"
start=$(date +%s.%N)
t=$(mktemp)
TIMEFORMAT='%U %S'
{ time "$@"; } 2> "$t"
rc=$?
end=$(date +%s.%N)
out=""; prev=""
for a in "$@"; do [ "$prev" = "-o" ] && out=$a; prev=$a; done
head -n -1 "$t" >&2
cpu=$(tail -n 1 "$t" | awk '{print $1 + $2}')
rm -f "$t"
echo "$start $end $cpu $out" >> "$log"
exit $rc
