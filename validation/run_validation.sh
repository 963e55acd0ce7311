#!/usr/bin/env bash
# Thin wrapper: run the validation with the system Python (Debian's python3-h5py, python3-numpy).
#   validation/run_validation.sh --runs E,M,P,D --revolutions 40 --threads 2
#   validation/run_validation.sh --tiny --build build      # CI smoke test (scripts/test.sh)
#   validation/run_validation.sh sensitivity --build build # short-drum variants (sensitivity.py)
#   validation/run_validation.sh sensitivity --wall-study --build build  # the lattice wall
#   validation/run_validation.sh wall-drive validation/work/E validation/work/M  # wall torque budget
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${GRANCYL_VALIDATION_PYTHON:-/usr/bin/python3}
case "${1:-}" in
  -h|--help)
    sed -n "2,7p" "$0" | sed "s/^# \{0,1\}//"
    if "$PY" -c 'import h5py, numpy' 2>/dev/null; then
      printf '\nThe options of validation/run_validation.py:\n'
      exec "$PY" validation/run_validation.py --help
    fi
    printf '\n(%s lacks h5py/numpy: apt-get install python3-h5py python3-numpy)\n' "$PY"
    exit 0 ;;
esac
if ! "$PY" -c 'import h5py, numpy' 2>/dev/null; then
  echo "run_validation.sh: $PY lacks h5py/numpy (apt-get install python3-h5py python3-numpy)" >&2
  exit 2
fi
SCRIPT=validation/run_validation.py
case "${1:-}" in
  sensitivity) SCRIPT=validation/sensitivity.py; shift ;;
  wall-drive) SCRIPT=validation/wall_drive.py; shift ;;
esac
exec "$PY" "$SCRIPT" "$@"
