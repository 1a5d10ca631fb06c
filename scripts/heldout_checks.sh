#!/usr/bin/env bash
# The held-out checks of docs/RESULTS.md (issue 14, item 4):
#  1. Table I's ds runs evaluated again on a second set of 1000 initial states (seed 20250; the
#     table's is 20240), with P* bracketed on both sets. dsrl eval rewrites DIR/eval.json, so the
#     runs are copied (config, task, policy) into OUT first and the table's directory is left as is.
#  2. ds (quick budget, seeds 1 2 3, nothing tuned) against P* on two task files no default was
#     chosen on, docs/examples/two-mass-spring.toml (linear) and pendulum-swing.toml (nonlinear
#     ODE), on rmdp (Table I's observation for ds) and rmdp-compact (dsrl train's default), P*
#     bracketed on the same 1000 states (seed 20240).
# Usage: scripts/heldout_checks.sh OUT [TABLE1]
#   TABLE1: a finished `dsrl reproduce table1 --budget quick --seeds 3` directory (default
#   runs/table1). DSRL: the binary (default build/dsrl). JOBS: runs in parallel (default 1).
# Finished runs in OUT are reused (dsrl compare), so an interrupted check continues.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/heldout_checks.sh OUT [TABLE1]}
table1=${2:-runs/table1}
dsrl=${DSRL:-build/dsrl}
jobs=${JOBS:-1}
seeds="20240 20250"
mkdir -p "$out/table1-ds"
names=$(python3 -c 'import json, sys
for line in open(sys.argv[1]):
    e = json.loads(line)
    if e["config"]["reward"] == "ds": print(e["name"])' "$table1/manifest.jsonl")
for name in $names; do
  run="$out/table1-ds/$name"
  mkdir -p "$run"
  cp "$table1/runs/$name/"{config.toml,task.toml,policy.dsrl} "$run/"
  for s in $seeds; do
    "$dsrl" eval --run "$run" --points 1000 --seed "$s" --json > "$run.eval-$s.json"
  done
done
for T in 15 20 30; do
  for s in $seeds; do
    "$dsrl" optimal --task dcmotor --deadline "$T" --points 1000 --seed "$s" --json \
      > "$out/pstar-dcmotor-T$T-$s.json"
  done
done
for entry in two-mass-spring:21,25 pendulum-swing:50,60; do
  name=${entry%%:*} deadlines=${entry#*:}
  for obs in rmdp rmdp-compact; do
    "$dsrl" compare --task "docs/examples/$name.toml" --deadlines "$deadlines" --rewards ds \
      --seeds 3 --seed 1 --budget quick --obs "$obs" --guide none --jobs "$jobs" \
      --out "$out/$name-$obs" --json > "$out/$name-$obs.json"
  done
  for T in ${deadlines//,/ }; do
    "$dsrl" optimal --task "docs/examples/$name.toml" --deadline "$T" --points 1000 --seed 20240 \
      --json > "$out/pstar-$name-T$T-20240.json"
  done
done
python3 - "$out" <<'PY'
import glob, json, sys
out = sys.argv[1]
load = lambda p: json.load(open(p))
def cell(rates, cis):
    lo = sum(c[0] for c in cis) / len(cis) * 100
    hi = sum(c[1] for c in cis) / len(cis) * 100
    return (f"{sum(rates) / len(rates) * 100:.1f} | {min(rates) * 100:.1f}–{max(rates) * 100:.1f} "
            f"| [{lo:.1f}, {hi:.1f}]")
def pstar(p):
    o = load(p)
    return f"[{o['p_star_lo'] * 100:.1f}, {o['p_star_hi'] * 100:.1f}]", o["p_star_lo"], o["seconds"]
print("| T | states (seed) | ds mean | min–max of 3 seeds | CI95 (mean of ends) | P* bracket | P*lo − mean |")
print("|---|---|---|---|---|---|---|")
for T in (15, 20, 30):
    for s in (20240, 20250):
        evals = [load(p) for p in sorted(glob.glob(f"{out}/table1-ds/*.eval-{s}.json"))]
        evals = [e for e in evals if e["deadline"] == T]
        rates = [e["ds_rate"] for e in evals]
        b, lo, _ = pstar(f"{out}/pstar-dcmotor-T{T}-{s}.json")
        print(f"| {T} | {s} | {cell(rates, [e['ci95'] for e in evals])} | {b} "
              f"| {(lo - sum(rates) / len(rates)) * 100:.1f} |")
print()
print("| task | obs | T | ds mean | min–max (seeds 1–3) | CI95 (mean of ends) | P* bracket | P*lo − mean "
      "| train s/run | P* s |")
print("|---|---|---|---|---|---|---|---|---|---|")
for name in ("two-mass-spring", "pendulum-swing"):
    for obs in ("rmdp", "rmdp-compact"):
        c = load(f"{out}/{name}-{obs}.json")
        for T in sorted({r["deadline"] for r in c["rows"]}):
            rows = [r for r in c["rows"] if r["deadline"] == T]
            rates = [r["ds_rate"] for r in rows]
            secs = sum(r["train_seconds"] for r in rows) / len(rows)
            b, lo, ps = pstar(f"{out}/pstar-{name}-T{T}-20240.json")
            print(f"| {name} | {obs} | {T} | {cell(rates, [r['ci95'] for r in rows])} | {b} "
                  f"| {(lo - sum(rates) / len(rates)) * 100:.1f} | {secs:.0f} | {ps:.0f} |")
PY
