#!/usr/bin/env bash
# dsrl's main job on a built-in task, as a first look after set-up: train a deadline-safe controller
# for the DC motor at T = 20 with `dsrl train`'s defaults (deadline-safe reward on the compact
# R-MDP observation, 64-64 SAC guided by dsrl's witness search, 150k steps), evaluate it on 1000
# initial states with a 95 % interval, bracket the best achievable rate P* on the same states, and
# plot the training curve.
# Takes about a minute on one core.
# Usage: scripts/first_run.sh [OUT]   (default runs/first-run)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-runs/first-run}
dsrl=build/dsrl
rm -rf "$out"
mkdir -p "$out"
echo "first run: training a DC motor controller at T = 20 in $out/run"
"$dsrl" train --task dcmotor --deadline 20 --seed 0 --out "$out/run" --json > "$out/train.json"
"$dsrl" eval --run "$out/run" --points 1000 --seed 20240 --json > "$out/eval.json"
"$dsrl" optimal --task dcmotor --deadline 20 --points 1000 --seed 20240 --json > "$out/optimal.json"
"$dsrl" plot "$out/run" --out "$out" --json > /dev/null
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
e = json.load(open(f"{out}/eval.json"))
o = json.load(open(f"{out}/optimal.json"))
t = json.load(open(f"{out}/train.json"))
print(f"first run: deadline-safe rate {100 * e['ds_rate']:.1f} % "
      f"(95 % interval {100 * e['ci95'][0]:.1f}-{100 * e['ci95'][1]:.1f}) on 1000 initial states; "
      f"best achievable P* in [{100 * o['p_star_lo']:.1f}, {100 * o['p_star_hi']:.1f}] %; "
      f"trained {t['steps']} steps in {t['wall_s']:.0f} s; curve {out}/dcmotor-curves.png")
PY
