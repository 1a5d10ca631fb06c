#!/usr/bin/env bash
# Builds dsrl's libFuzzer targets with clang (libFuzzer + ASan + UBSan) and runs each briefly:
#   formula      the STL parser, printer and monitor (fuzz/formula_fuzz.cpp)
#   task         the task loader, TOML text -> task -> TOML (fuzz/task_fuzz.cpp)
#   run_readers  config.toml, progress.csv, policy and checkpoint readers (fuzz/run_readers_fuzz.cpp)
# Fails if a fuzzer finds a crash, a sanitizer report or a mismatch; the input is kept in
# build/fuzz/. Inputs found once are kept as regression inputs in the target's corpus folder.
# Skips (exit 0) when clang++ is not installed. DSRL_FUZZ_SECONDS sets each run's time (20).
set -euo pipefail
cd "$(dirname "$0")/.."

clang=""
for candidate in clang++ clang++-14; do
  if command -v "$candidate" > /dev/null 2>&1; then clang=$candidate; break; fi
done
if [ -z "$clang" ]; then
  echo "fuzz.sh: clang++ not found; skipping the fuzzers"
  exit 0
fi

out=build/fuzz
mkdir -p "$out/obj"
# NDEBUG as in the release build users run: toml++'s internal debug assertions fire on some
# malformed TOML (seen: "[/") before its parser reports the error it reports with NDEBUG; dsrl's own
# DSRL_ASSERT checks do not depend on NDEBUG.
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
       -DNDEBUG -DEIGEN_MPL2_ONLY -Iinclude -I/usr/include/eigen3)
newest_header=$(find include src -name '*.h' -printf '%T@\n' | sort -n | tail -1)

# Compiles a source into build/fuzz/obj unless its object is newer than it and every header.
object_of() { echo "$out/obj/$(echo "$1" | tr '/' '_').o"; }
export -f object_of
export clang out newest_header
export FLAGS_STRING="${flags[*]}"

# The sources of each target (the modules it needs, below and including the one it fuzzes).
formula_sources=(src/spec/*.cpp src/core/*.cpp)
task_sources=(src/core/*.cpp src/plant/*.cpp src/task/*.cpp)
run_sources=(src/core/*.cpp src/plant/*.cpp src/task/*.cpp src/spec/*.cpp src/reward/*.cpp
             src/env/*.cpp src/nn/*.cpp src/agent/*.cpp src/eval/*.cpp
             src/controller/sac_export.cpp src/controller/network.cpp
             src/run/config.cpp src/run/agents.cpp src/run/guide.cpp src/run/progress.cpp)
all_sources=$(printf '%s\n' "${formula_sources[@]}" "${task_sources[@]}" "${run_sources[@]}" \
              fuzz/formula_fuzz.cpp fuzz/task_fuzz.cpp fuzz/run_readers_fuzz.cpp | sort -u)
echo "fuzz.sh: compiling with $clang"
printf '%s\n' $all_sources | xargs -P "${DSRL_JOBS:-$(nproc)}" -I{} bash -c \
  'flags=($FLAGS_STRING); source={}; object=$(object_of "$source");
   if [ -f "$object" ] && [ "$object" -nt "$source" ] &&
      awk -v a="$(stat -c %Y "$object")" -v b="$newest_header" "BEGIN{exit !(a > b)}"; then exit 0; fi
   case "$source" in  # the CPU paths of the float kernels, as src/nn/CMakeLists.txt compiles them
     */kernels_avx2.cpp) flags+=(-mavx2 -mfma) ;;
     */kernels_avx512.cpp) flags+=(-mavx512f -mavx2 -mfma) ;;
   esac
   "$clang" "${flags[@]}" -c "$source" -o "$object.tmp" && mv "$object.tmp" "$object"'

link() {
  local name=$1; shift
  local objects=()
  for s in "$@"; do objects+=("$(object_of "$s")"); done
  "$clang" -fsanitize=fuzzer,address,undefined "${objects[@]}" -lfmt -lmuparser -o "$out/$name"
}
link formula_fuzz "${formula_sources[@]}" fuzz/formula_fuzz.cpp
link task_fuzz "${task_sources[@]}" fuzz/task_fuzz.cpp
link run_readers_fuzz "${run_sources[@]}" fuzz/run_readers_fuzz.cpp

seconds=${DSRL_FUZZ_SECONDS:-20}
status=0
run_target() {
  local name=$1 corpus=$2; shift 2
  local work
  work=$(mktemp -d)
  echo "fuzz.sh: running $name for ${seconds}s"
  # A fixed seed (DSRL_FUZZ_SEED) makes a CI run explore the same way each time.
  if ! "$out/$name" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=1024 \
      -seed="${DSRL_FUZZ_SEED:-1}" \
      -artifact_prefix="$out/$name-" -print_final_stats=1 "$@" "$work" "$corpus" \
      > "$out/$name.log" 2>&1; then
    tail -n 40 "$out/$name.log"
    echo "fuzz.sh: $name found a problem; the input is in $out/ ($name-crash-*, -timeout-*, -oom-*)"
    status=1
  else
    grep -E "^stat::number_of_executed_units|^stat::new_units_added" "$out/$name.log" || true
  fi
  rm -rf "$work"
}
run_target formula_fuzz fuzz/corpus -max_len=512 -dict=fuzz/formula.dict
run_target task_fuzz fuzz/corpus-task -max_len=4096
run_target run_readers_fuzz fuzz/corpus-run -max_len=8192
[ "$status" = 0 ] && echo "fuzz.sh: no crash"
exit "$status"
