#!/usr/bin/env bash
# Builds the STL parser fuzzer with clang (libFuzzer + ASan + UBSan) and runs it briefly.
# Fails if the fuzzer finds a crash, a sanitizer report or a round-trip/monitor mismatch.
# Skips (exit 0) when clang++ is not installed. DSRL_FUZZ_SECONDS overrides the run time (20).
set -euo pipefail
cd "$(dirname "$0")/.."

clang=""
for candidate in clang++ clang++-14; do
  if command -v "$candidate" > /dev/null 2>&1; then clang=$candidate; break; fi
done
if [ -z "$clang" ]; then
  echo "fuzz.sh: clang++ not found; skipping the formula fuzzer"
  exit 0
fi

out=build/fuzz
binary=$out/formula_fuzz
mkdir -p "$out"
# The spec module needs only core/error.cpp of its one dependency; leaving out the Eigen parts
# of core keeps the sanitizer build well under a minute.
sources=(src/spec/*.cpp src/core/error.cpp fuzz/formula_fuzz.cpp)
rebuild=0
if [ ! -x "$binary" ]; then rebuild=1; fi
for f in "${sources[@]}" include/dsrl/spec/*.h include/dsrl/core/*.h src/spec/*.h; do
  if [ "$f" -nt "$binary" ]; then rebuild=1; fi
done
if [ "$rebuild" = 1 ]; then
  echo "fuzz.sh: building $binary with $clang"
  "$clang" -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
    -Iinclude -Isrc "${sources[@]}" -lfmt -o "$binary.tmp"
  mv "$binary.tmp" "$binary"
fi

seconds=${DSRL_FUZZ_SECONDS:-20}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "fuzz.sh: running the formula fuzzer for ${seconds}s"
if ! "$binary" -max_total_time="$seconds" -max_len=512 -timeout=5 -rss_limit_mb=1024 \
    -dict=fuzz/formula.dict -artifact_prefix="$out/" -print_final_stats=1 \
    "$work" fuzz/corpus > "$out/last_run.log" 2>&1; then
  tail -n 40 "$out/last_run.log"
  echo "fuzz.sh: the formula fuzzer found a problem; the input is in $out/ (crash-*, timeout-*, oom-*)"
  exit 1
fi
grep -E "^stat::number_of_executed_units|^stat::new_units_added" "$out/last_run.log" || true
echo "fuzz.sh: no crash"
