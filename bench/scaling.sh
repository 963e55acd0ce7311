#!/usr/bin/env bash
# Cost against N at fixed fill (rho about 0.3, D = 30): N = 5k, 20k, 70k, 250k with L scaled.
# Prints ns per particle-step for each; the issue asks for all four within 1.3x of each other.
#   bench/scaling.sh [BUILD_DIR] [THREADS]
set -euo pipefail
case "${1:-}" in -h|--help) sed -n "2,4p" "$0" | sed "s/^# \{0,1\}//"; exit 0 ;; esac
BUILD=$(cd "${1:-build}" && pwd)
T=${2:-1}
STEPS=${STEPS:-600}
WORK=${WORK:-/tmp/grancyl-scaling}
mkdir -p "$WORK"
printf "%8s %8s %14s %14s\n" N L "wall ns/pstep" "CPU ns/pstep"
for n in 5000 20000 70000 250000; do
  L=$(echo "120 * $n / 18800" | bc -l)
  line=$("$BUILD"/bench/bench_drum -n "$n" --length "$L" --settle 6000 --steps "$STEPS" \
          --threads "$T" --state "$WORK/state_$n.h5" | grep '^threads')
  wall=$(echo "$line" | awk '{print $3}')
  cpu=$(echo "$line" | sed 's/.*CPU \([0-9.]*\) ns.*/\1/')
  printf "%8d %8.1f %14s %14s\n" "$n" "$L" "$wall" "$cpu"
done
