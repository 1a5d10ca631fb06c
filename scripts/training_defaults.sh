#!/usr/bin/env bash
# The evidence behind docs/TRAINING.md: `dsrl train` with its unguided defaults (nothing but task,
# reward, observation and seed given) on built-in tasks and the example task files, each run evaluated on
# 1000 initial states, beside the bracket on the best achievable rate P*.
# Usage: scripts/training_defaults.sh OUT [SEEDS] [OBS]
#   (default seeds "0 1 2", observations "rmdp-compact rmdp", tasks as TASKS says; one run at a time)
# Prints one markdown row per task and observation: mean and range of the rate over the seeds,
# P*'s bracket, and the mean training wall time.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/training_defaults.sh OUT [SEEDS]}
seeds=${2:-"0 1 2"}
observations=${3:-"rmdp-compact rmdp"}
dsrl=build/dsrl
read -r -a tasks <<< "${TASKS:-dcmotor docs/examples/spring.toml docs/examples/double-integrator.toml attitude-reach}"
mkdir -p "$out"
echo "| task | T | obs | ds rate (mean, min-max) | P* bracket | train s/run |"
echo "|---|---|---|---|---|---|"
for task in "${tasks[@]}"; do
  name=$(basename "$task" .toml)
  "$dsrl" optimal --task "$task" --points 1000 --seed 20240 --json > "$out/$name.optimal.json"
  for obs in $observations; do
    for seed in $seeds; do
      run="$out/$name-$obs-$seed"
      # A run without a policy was killed before its first checkpoint: train it again.
      [ -f "$run/policy.dsrl" ] || "$dsrl" train --task "$task" --obs "$obs" --seed "$seed" \
        --guide none --overwrite --out "$run" --json > "$run.train.json"
      "$dsrl" eval --run "$run" --points 1000 --seed 20240 --json > "$run.eval.json"
    done
    python3 - "$out" "$name" "$obs" "$seeds" <<'PY'
import json, sys
out, name, obs, seeds = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4].split()
rates = [json.load(open(f"{out}/{name}-{obs}-{s}.eval.json"))["ds_rate"] * 100 for s in seeds]
secs = [json.load(open(f"{out}/{name}-{obs}-{s}.train.json"))["wall_s"] for s in seeds]
deadline = json.load(open(f"{out}/{name}-{obs}-{seeds[0]}.eval.json"))["deadline"]
o = json.load(open(f"{out}/{name}.optimal.json"))
print(f"| {name} | {deadline} | {obs} | {sum(rates) / len(rates):.1f} ({min(rates):.1f}-{max(rates):.1f}) "
      f"| [{o['p_star_lo'] * 100:.1f}, {o['p_star_hi'] * 100:.1f}] | {sum(secs) / len(secs):.0f} |")
PY
  done
done
