#!/usr/bin/env bash
# Guided against unguided SAC (docs/TRAINING.md, "Guided training"; docs/RESULTS.md): trains
# `dsrl train --guide G` with nothing else but the task, the deadline and the seed, and evaluates
# each run on the 1000 states of seed 20240 (the states of dsrl optimal --seed 20240).
# Usage: scripts/guided_checks.sh OUT GUIDE "TASK:T ..." "SEEDS" [EXTRA dsrl train options...]
#   e.g. scripts/guided_checks.sh runs/guided witnesses "docs/examples/pendulum-swing.toml:60" "1 2 3"
# DSRL: the binary (default build/dsrl). Finished runs in OUT are reused. Prints one line per run:
# task T seed ds_rate wall_s guide_s.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/guided_checks.sh OUT GUIDE TASKS SEEDS [EXTRA...]}
guide=${2:?}
tasks=${3:?}
seeds=${4:?}
shift 4
dsrl=${DSRL:-build/dsrl}
mkdir -p "$out"
for entry in $tasks; do
  task=${entry%%:*} T=${entry#*:}
  name=$(basename "$task" .toml)
  for s in $seeds; do
    run="$out/$name-T$T-$guide-s$s"
    if [ ! -f "$run.train.json" ]; then
      rm -rf "$run"
      nice -n 10 "$dsrl" train --task "$task" --deadline "$T" --seed "$s" --guide "$guide" "$@" \
        --out "$run" --json > "$run.train.json"
    fi
    [ -f "$run.eval.json" ] || nice -n 10 "$dsrl" eval --run "$run" --points 1000 --seed 20240 \
      --json > "$run.eval.json"
    python3 - "$run" "$name" "$T" "$s" <<'PY'
import json, sys
run, name, T, s = sys.argv[1:]
t = json.load(open(run + ".train.json")); e = json.load(open(run + ".eval.json"))
print(f"{name} T={T} seed={s} ds={e['ds_rate'] * 100:.1f} ci=[{e['ci95'][0] * 100:.1f}, "
      f"{e['ci95'][1] * 100:.1f}] wall_s={t['wall_s']:.1f} guide_s={t.get('guide_s', 0):.1f}")
PY
  done
done
