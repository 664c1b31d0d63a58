#!/usr/bin/env bash
# Builds the libFuzzer targets with clang-14 (AddressSanitizer, leak detection) in build-fuzz/
# and runs each for SECONDS (default 60) from its seed corpus in tests/fuzz/corpus/ (copied, so
# the committed seeds stay as they are). Fails on any crash, leak, timeout or out-of-memory;
# prints executions and coverage per target. Installs clang-14 and libfuzzer-14-dev if missing.
#   tests/fuzz/run.sh [SECONDS]       run every target
#   tests/fuzz/run.sh --make-seeds    rewrite the seed corpora
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$root/build-fuzz"
secs=60 make_seeds=0
case "${1:-}" in
  --make-seeds) make_seeds=1 ;;
  "") ;;
  *) [[ $1 =~ ^[0-9]+$ ]] || { echo "usage: tests/fuzz/run.sh [SECONDS | --make-seeds]" >&2; exit 2; }; secs=$1 ;;
esac
missing=()
for p in clang-14 libfuzzer-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
mkdir -p "$build"
cmake -S "$root" -B "$build" -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSKYSEP_FUZZ=ON -DSKYSEP_BUILD_TESTS=OFF \
  -DSKYSEP_BUILD_BENCHMARKS=OFF -DSKYSEP_PYTHON=OFF -DSKYSEP_DASHBOARD=OFF > "$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
targets=(fuzz_wire fuzz_config fuzz_files)
cmake --build "$build" -j "${SKYSEP_JOBS:-2}" --target "${targets[@]}" make_seeds > "$build/build.log" 2>&1 \
  || { tail -50 "$build/build.log"; exit 1; }
if [ $make_seeds = 1 ]; then
  rm -rf "$root/tests/fuzz/corpus"
  "$build/tests/fuzz/make_seeds" "$root/tests/fuzz/corpus"
  exit 0
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
status=0
for t in "${targets[@]}"; do
  mkdir -p "$work/$t"
  cp "$root/tests/fuzz/corpus/$t/"* "$work/$t/"
  log="$work/$t.log"
  # -timeout: one input over 10 s is a hang; -rss_limit_mb: a run over 2 GB is a failure.
  if (cd "$work" && "$build/tests/fuzz/$t" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1 "$work/$t" > "$log" 2>&1); then
    result=ok
  else
    result=FAILED; status=1
    tail -40 "$log"
  fi
  execs="$(awk '/stat::number_of_executed_units/ { print $2 }' "$log")"
  cov="$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -1)"
  echo "fuzz $t: $result, ${execs:-?} executions in ${secs} s, $cov, corpus $(ls "$work/$t" | wc -l) inputs"
done
exit $status
