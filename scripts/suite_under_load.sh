#!/usr/bin/env bash
# The whole test suite while two busy loops keep both cores busy (no test's verdict may depend
# on the machine's speed: docs/reliability.md). Runs the built suite RUNS times (default 3)
# and stops at the first failure. Usage: bash scripts/suite_under_load.sh [RUNS=3]
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../build"
runs="${1:-3}"
( while :; do :; done ) & load1=$!
( while :; do :; done ) & load2=$!
trap 'kill $load1 $load2 2>/dev/null' EXIT
for i in $(seq 1 "$runs"); do
  start=$(date +%s)
  if ! ctest -j2 --output-on-failure > "suite_under_load_$i.log" 2>&1; then
    echo "suite under load: run $i failed, see build/suite_under_load_$i.log"
    exit 1
  fi
  echo "suite under load: run $i passed in $(( $(date +%s) - start )) s"
done
