#!/bin/sh
# The dsrl binary under DSRL_CPU=generic, avx2 and avx512: `bench sac-update --json` reports the
# path it ran; the same short SAC training run (300 updates) gives the same progress row on every
# path, timing columns aside: avx2 and avx512 identical, generic within 1e-4 relative (the paths
# differ by rounding only, which 300 updates amplify to about 1e-8 here; a kernel computing
# something else differs at once by far more). A path the CPU lacks, and an unknown one, are refused
# with one line on stderr and exit status 1. Where qemu-x86_64 (Debian's qemu-user) is installed,
# the same binary also runs on emulated CPUs without AVX (Nehalem) and without AVX-512 (Haswell),
# choosing generic and avx2 by itself, with the same progress row within 1e-4 (the emulator's
# floating point differs slightly from the hardware's, on every path). Usage:
# cpu_paths_cli_test.sh path/to/dsrl
set -u
ulimit -c 0  # an emulated SIGILL would leave a core file
dsrl=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failed=0
fail() {
  echo "FAIL: $*"
  failed=1
}

# $1 value of DSRL_CPU, $2 expected stderr line
expect_refused() {
  DSRL_CPU=$1 "$dsrl" bench sac-update --hidden 8 --batch 4 --seconds 0.01 >"$tmp/out" 2>"$tmp/err"
  rc=$?
  [ "$rc" -eq 1 ] || fail "DSRL_CPU=$1: exit status $rc, expected 1"
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "DSRL_CPU=$1: stderr is not one line: $(cat "$tmp/err")"
  case "$(cat "$tmp/err")" in
    "$2"*) ;;
    *) fail "DSRL_CPU=$1: stderr '$(cat "$tmp/err")', expected it to start with '$2'" ;;
  esac
  [ ! -s "$tmp/out" ] || fail "DSRL_CPU=$1: printed on stdout: $(cat "$tmp/out")"
}

expect_refused sse9 "dsrl: error: DSRL_CPU=sse9: unknown CPU path (use generic, avx2 or avx512)"

ran=""
for path in generic avx2 avx512; do
  if ! DSRL_CPU=$path "$dsrl" bench sac-update --obs 3 --act 1 --hidden 16,16 --batch 8 \
      --seconds 0.05 --json >"$tmp/bench" 2>"$tmp/err"; then
    if grep -q "this CPU lacks" "$tmp/err"; then
      echo "skipped: this CPU has no $path path"
      expect_refused "$path" "dsrl: error: DSRL_CPU=$path: this CPU lacks"
      continue
    fi
    fail "DSRL_CPU=$path bench: $(cat "$tmp/err")"
    continue
  fi
  grep -q "\"cpu\":\"$path\"" "$tmp/bench" || fail "DSRL_CPU=$path bench reported: $(cat "$tmp/bench")"
  DSRL_CPU=$path "$dsrl" train --task pendulum --reward native --obs plain --guide none \
    --hidden 32,32 --batch 32 --steps 400 --learning-starts 100 --eval-every 400 --eval-points 4 --seed 3 \
    --out "$tmp/run-$path" --json >/dev/null 2>"$tmp/err" || fail "DSRL_CPU=$path train: $(cat "$tmp/err")"
  # progress.csv without wall_s and steps_per_s
  cut -d, -f1,4- "$tmp/run-$path/progress.csv" >"$tmp/progress-$path"
  ran="$ran $path"
done

if [ -f "$tmp/progress-avx512" ] && [ -f "$tmp/progress-avx2" ]; then
  cmp -s "$tmp/progress-avx512" "$tmp/progress-avx2" ||
    fail "avx2 and avx512 differ: $(diff "$tmp/progress-avx512" "$tmp/progress-avx2")"
fi
best=""
for path in avx512 avx2; do
  if [ -z "$best" ] && [ -f "$tmp/progress-$path" ]; then best=$path; fi
done
# $1, $2 progress files (first row the header), $3 what is compared: fails unless every value of
# $2 is within 1e-4 relative (absolute below 1) of $1's.
expect_close() {
  paste -d, "$1" "$2" | awk -F, -v what="$3" '
    NR == 1 { n = NF / 2; next }
    {
      for (i = 1; i <= n; ++i) {
        a = $i; b = $(i + n); d = a - b; if (d < 0) d = -d
        m = a < 0 ? -a : a; if (m < 1) m = 1
        if (d > 1e-4 * m) { printf "FAIL: %s, column %d: %s vs %s\n", what, i, b, a; bad = 1 }
      }
    }
    END { exit bad }' || failed=1
}

if [ -n "$best" ] && [ -f "$tmp/progress-generic" ]; then
  expect_close "$tmp/progress-$best" "$tmp/progress-generic" "generic vs $best"
fi

if [ -n "$best" ] && [ "$(uname -m)" = x86_64 ] && command -v qemu-x86_64 >/dev/null 2>&1; then
  for model in Nehalem:generic Haswell:avx2; do
    cpu=${model%%:*}
    want=${model#*:}
    qemu-x86_64 -cpu "$cpu" "$dsrl" bench sac-update --obs 3 --act 1 --hidden 16,16 --batch 8 \
      --seconds 0.05 --json >"$tmp/bench" 2>"$tmp/err" || fail "qemu -cpu $cpu bench: $(cat "$tmp/err")"
    grep -q "\"cpu\":\"$want\"" "$tmp/bench" ||
      fail "qemu -cpu $cpu: expected the $want path, bench reported: $(cat "$tmp/bench")"
    qemu-x86_64 -cpu "$cpu" "$dsrl" train --task pendulum --reward native --obs plain \
      --hidden 32,32 --batch 32 --steps 400 --learning-starts 100 --eval-every 400 \
      --eval-points 4 --seed 3 --out "$tmp/qemu-$cpu" --json >/dev/null 2>"$tmp/err" ||
      fail "qemu -cpu $cpu train: $(tail -1 "$tmp/err")"
    if [ -f "$tmp/qemu-$cpu/progress.csv" ]; then
      cut -d, -f1,4- "$tmp/qemu-$cpu/progress.csv" >"$tmp/progress-qemu-$cpu"
      expect_close "$tmp/progress-$best" "$tmp/progress-qemu-$cpu" "qemu -cpu $cpu vs $best"
    fi
    ran="$ran qemu-$cpu"
  done
else
  echo "skipped: qemu-x86_64 not installed (qemu-user), so no run on an emulated older CPU"
fi
[ -n "$ran" ] || fail "no path ran"
[ "$failed" -eq 0 ] && echo "ok:$ran"
exit "$failed"
