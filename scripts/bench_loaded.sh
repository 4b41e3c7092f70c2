#!/bin/sh
# bench_loaded.sh -- the figures of issue 20's "What must be shown", on this
# machine (`make bench-loaded`; not part of `make check`):
#   1. 1 thread against 2 (the measured team, and --fixed-threads) with one
#      CPU-bound process (`yes`) pinned to the last core beside the run, at
#      1e4 and 1e5 particles and for compression case 2 (3000 steps);
#   2. at 1e5 particles on 2 threads: the measured variant, what a CPU
#      with AVX2 and without AVX-512 runs (SPHSOIL_MAX_ISA=avx2: the
#      calibration between avx2 and avx2t), each AVX2 variant forced
#      (--lanes 1, 2), the one-lane rows (--lanes 0) and, when built, the
#      SIMD=0 build (build-scalar/sphsoil-bench: make SIMD=0 BUILD=build-scalar);
#   3. compression case 1 with the default thread count (sphsoil run);
#   4. two concurrent jobs of `sphsoil serve` (2 workers) against the same
#      two jobs one after the other (1 worker).
# Prints the CPU and the load average before each part: on a shared
# machine compare alternate runs against another build (SPHSOIL_BUILD_DIR).
# Usage: scripts/bench_loaded.sh [PARTS]   (PARTS: any of 1234, default all)
set -eu

PARTS=${1:-1234}
B=${SPHSOIL_BUILD_DIR:-build}
BENCH=$B/sphsoil-bench
BIN=$B/sphsoil
[ -x "$BENCH" ] && [ -x "$BIN" ] || { echo "bench_loaded.sh: build $BIN and $BENCH first (make all bench)" >&2; exit 1; }
CORES=$(nproc)
LAST=$((CORES - 1))
TMP=$(mktemp -d /tmp/sphsoil-loaded-XXXXXX)
YES=
SVC=
cleanup() {
  [ -n "$YES" ] && kill "$YES" 2>/dev/null || true
  if [ -n "$SVC" ]; then kill -TERM "$SVC" 2>/dev/null || true; wait "$SVC" 2>/dev/null || true; fi
  rm -rf "$TMP"
}
trap cleanup EXIT INT TERM

load() { echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"; }
echo "cpu: $(sed -n 's/^model name[^:]*: //p' /proc/cpuinfo | head -1), $CORES online; build $B"
load

# wall seconds of a bench row (its JSON line), and the share on 1 thread
row() { # N THREADS [options]
  n=$1; t=$2; shift 2
  "$BENCH" --sizes "$n" --threads "$t" "$@" | sed -n 's/^{\(.*\)}$/\1/p' | tr -d '"' | tr ',' '\n' |
    awk -F': ' '$1 ~ /wall_s|particle_steps_per_s|one_thread_share|variant$/ {printf "%s %s  ", $1, $2} END {print ""}'
}
case_wall() { # THREADS [options]
  t=$1; shift
  "$BENCH" --case cases/compression_case2.json --threads "$t" --max-steps 3000 "$@" |
    sed -n 's/.* run \([0-9.]*\) s wall.*/\1 s/p; s/^  threads: /  /p' | tr '\n' ' '
  echo
}

if echo "$PARTS" | grep -q 1; then
  echo
  echo "== 1. one \`yes\` pinned to core $LAST beside the run"
  taskset -c "$LAST" yes >/dev/null &
  YES=$!
  sleep 1
  load
  for n in 1e4 1e5; do
    echo "N = $n, 1 thread:                 $(row $n 1 --budget 3e7)"
    echo "N = $n, 2 threads (measured team): $(row $n 2 --budget 3e7)"
    echo "N = $n, 2 threads (fixed):         $(row $n 2 --budget 3e7 --fixed-threads)"
  done
  echo "compression case 2, 3000 steps, 1 thread:          $(case_wall 1)"
  echo "compression case 2, 3000 steps, 2 threads:         $(case_wall 2)"
  echo "compression case 2, 3000 steps, 2 threads (fixed): $(case_wall 2 --fixed-threads 1)"
  kill "$YES"
  YES=
fi

if echo "$PARTS" | grep -q 2; then
  echo
  echo "== 2. pair variants at 1e5 particles, 2 threads"
  load
  echo "measured variant: $(row 1e5 2 --budget 3e7)"
  echo "AVX2-only CPU:    $(SPHSOIL_MAX_ISA=avx2 row 1e5 2 --budget 3e7)"
  echo "avx2 forced:      $(row 1e5 2 --budget 3e7 --lanes 1)"
  echo "avx2t forced:     $(row 1e5 2 --budget 3e7 --lanes 2)"
  echo "one lane:         $(row 1e5 2 --budget 3e7 --lanes 0)"
  if [ -x "$B-scalar/sphsoil-bench" ]; then
    echo "SIMD=0 build:     $(BENCH=$B-scalar/sphsoil-bench row 1e5 2 --budget 3e7)"
  else
    echo "SIMD=0 build:     not built ($B-scalar/sphsoil-bench: make SIMD=0 BUILD=$B-scalar $B-scalar/sphsoil-bench)"
  fi
fi

if echo "$PARTS" | grep -q 3; then
  echo
  echo "== 3. compression case 1, default threads"
  load
  "$BIN" run cases/compression_case1.json -o "$TMP/c1.h5" --quiet | grep -E 'particle-steps/s|wall time|particles'
fi

if echo "$PARTS" | grep -q 4; then
  echo
  echo "== 4. two service jobs (compression case 2, 0.2 s each): concurrent on 2 workers, then one after the other"
  sed 's/"duration": *[0-9.eE+-]*/"duration": 0.2/' cases/compression_case2.json >"$TMP/job.json"
  submit() {
    curl -sf -X POST -H 'Content-Type: application/json' --data-binary @"$TMP/job.json" "$1/jobs" |
      sed -n 's/^{"id":"\([0-9a-f]\{32\}\)".*/\1/p'
  }
  status() { curl -sf "$1/jobs/$2" | sed -n 's/.*"status":"\([a-z]*\)".*/\1/p'; }
  wait_done() { while [ "$(status "$1" "$2")" != succeeded ]; do sleep 0.05; done; }
  for workers in 2 1; do
    mkfifo "$TMP/out$workers"
    "$BIN" serve --port 0 --data "$TMP/data$workers" --workers "$workers" >"$TMP/out$workers" 2>"$TMP/svc$workers.log" &
    SVC=$!
    read -r LINE <"$TMP/out$workers"
    URL=${LINE#listening on }
    load
    t0=$(date +%s.%N)
    if [ "$workers" = 2 ]; then
      A=$(submit "$URL"); C=$(submit "$URL")
      wait_done "$URL" "$A"; wait_done "$URL" "$C"
    else
      A=$(submit "$URL"); wait_done "$URL" "$A"
      C=$(submit "$URL"); wait_done "$URL" "$C"
    fi
    t1=$(date +%s.%N)
    echo "workers $workers: $(echo "$t0 $t1" | awk '{printf "%.2f", $2 - $1}') s for both"
    grep -o -E '[0-9]+ workers? x [0-9]+ threads?|job [0-9a-f]{6}|succeeded after [0-9.]+ s' "$TMP/svc$workers.log" |
      tr '\n' ' ' | sed 's/job \([0-9a-f]*\) succeeded/job \1: succeeded/g'
    echo
    kill -TERM "$SVC"; wait "$SVC" 2>/dev/null || true
    SVC=
  done
fi
