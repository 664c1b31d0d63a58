#!/usr/bin/env bash
# Runs one Python test file against the real third-party packages of ../shared/thirdparty
# (Gymnasium, PettingZoo, BlueSky with OpenAP): lays them out in BUILD/thirdparty with their
# setup.sh (about 30 s the first time), then pytest with their PYTHONPATH beside skysep's. Where
# that folder exists (CI, every development machine) nothing is skipped: a file that skips
# itself fails here.
#   with_thirdparty.sh SETUP_SH BUILD_DIR PYTHON TEST_FILE
set -euo pipefail
setup=$1 build=$2 py=$3 test=$4
pp="$(bash "$setup" "$build/thirdparty" 2> "$build/thirdparty-setup.log" | tail -1)" ||
  { echo "FAIL: $setup did not lay out the third-party packages:"; tail -20 "$build/thirdparty-setup.log"; exit 1; }
export PYTHONPATH="$pp:$build/python" BLUESKY_WORKDIR="$build/thirdparty/bluesky-work"
set +e
"$py" -m pytest -q -p no:cacheprovider "$test"
rc=$?
set -e
if [ $rc -eq 5 ]; then echo "FAIL: $test collected or ran nothing with the third-party packages present"; exit 1; fi
exit $rc
