#!/usr/bin/env bash
# Runs every GoogleTest suite through CTest (and the parser fuzzer briefly where clang is there).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${DSRL_JOBS:-$(nproc)}
if [ -x scripts/fuzz.sh ]; then bash scripts/fuzz.sh; fi
ort_modules=$PWD/.cache/onnxruntime-node/node_modules
if [ -z "${DSRL_ONNXRUNTIME_NODE_PATH:-}" ] && [ -d "$ort_modules/onnxruntime-node" ]; then
  export DSRL_ONNXRUNTIME_NODE_PATH=$ort_modules
fi
ctest --test-dir build --output-on-failure -j"$jobs"
