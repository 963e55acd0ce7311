#!/usr/bin/env bash
# grancyl against Debian's LAMMPS on Table I run E (../shared/peers/lammps), same machine,
# same run, 1 and 2 cores. Prints ns per particle-step for both and the ratio.
#   bench/compare_lammps.sh [BUILD_DIR]      (NRUN=steps timed, default 3000)
set -euo pipefail
case "${1:-}" in -h|--help) sed -n "2,4p" "$0" | sed "s/^# \{0,1\}//"; exit 0 ;; esac
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(cd "${1:-$ROOT/build}" && pwd)
PEER=${PEER:-$ROOT/../shared/peers/lammps}
NRUN=${NRUN:-3000}
WORK=${WORK:-/tmp/lammps-work}
command -v lmp >/dev/null || { apt-get update && apt-get install -y --no-install-recommends lammps openmpi-bin; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$WORK"
cp "$PEER"/*.lmp "$PEER"/gen_drum.py "$WORK"/
cd "$WORK"
[ -f drumE_init.data ] || /usr/bin/python3 gen_drum.py drumE_init.data 18800 30 120 >/dev/null
[ -f drumE_settled.data ] || mpirun -np 2 lmp -in in.drum_settle.lmp -var init drumE_init.data \
  -var out drumE_settled.data -var R 15 -var L 120 -var nsettle 6000 -var skin 0.8 \
  -var nstyle bin -var newt on -log log.settle >/dev/null
lammps_ns() {  # $1 = ranks: wall ns per particle-step of the timed segment
  local cmd=(lmp)
  [ "$1" -gt 1 ] && cmd=(mpirun -np "$1" --bind-to core lmp)
  "${cmd[@]}" -in in.drum_run.lmp -var data drumE_settled.data -var R 15 -var L 120 \
    -var nspin 2000 -var nrun "$NRUN" -var skin 0.8 -var nstyle bin -var newt on \
    -log "log.run_np$1" >/dev/null
  sed -n '/TIMED PRODUCTION/,$p' "log.run_np$1" | awk '/^Loop time of/ {print $4 / ($9 * $12) * 1e9; exit}'
}
declare -A L G
for t in 1 2; do L[$t]=$(lammps_ns $t); done
out=$("$BUILD"/bench/bench_drum --steps "$NRUN" --threads 1,2 --state "$WORK/grancyl_E_state.h5")
echo "$out"
for t in 1 2; do
  G[$t]=$(echo "$out" | awk -v t="$t" '$1 == "threads" && $2 == t":" {print $3; exit}')
done
echo
echo "Table I run E, N = 18800, dt = 0.005, drum turning, ns per particle-step (wall)"
printf "%-8s %12s %12s %8s\n" cores LAMMPS grancyl ratio
for t in 1 2; do
  printf "%-8s %12.1f %12.1f %7.2fx\n" "$t" "${L[$t]}" "${G[$t]}" "$(echo "${L[$t]} / ${G[$t]}" | bc -l)"
done
echo "LAMMPS contacts/neighbours: see $WORK/log.run_np1 (Ave neighs/atom); grancyl's above."
