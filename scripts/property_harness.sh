#!/usr/bin/env bash
# The long offline pass of the command-line property harness (tests/cli/property_harness.cpp):
# random valid task files through every dsrl command with tiny budgets, until CASES task x command
# cases have run. Each failing input is written to OUT/failures (task file + command); keep each
# one as a regression input in tests/cli/data/property.
# Usage: scripts/property_harness.sh [CASES] [SEED] [OUT]   (default 10000 1 property-harness)
# Needs a build with tests (cmake --build build --target dsrl cli_property_tests).
set -euo pipefail
cd "$(dirname "$0")/.."
cases=${1:-10000}
seed=${2:-1}
out=${3:-property-harness}
mkdir -p "$out"
rm -f "$out/cases.tsv"
DSRL_BINARY="${DSRL_BINARY:-$PWD/build/dsrl}" DSRL_PROPERTY_CASES="$cases" DSRL_PROPERTY_SEED="$seed" \
  DSRL_PROPERTY_TIMEOUT="${DSRL_PROPERTY_TIMEOUT:-60}" DSRL_PROPERTY_KEEP="$out/failures" \
  DSRL_PROPERTY_LOG="$out/cases.tsv" \
  "${DSRL_PROPERTY_TESTS:-build/tests/cli/cli_property_tests}" --gtest_filter=PropertyHarness.RandomTasksNeverAbortOrHang \
  | tee "$out/summary.txt"
