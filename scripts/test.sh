#!/usr/bin/env bash
# Installs what is needed (Debian 12, apt-get), builds, and runs the whole test suite.
#   ./scripts/test.sh            everything CI runs (unit + integration tests)
#   LABEL=unit ./scripts/test.sh only one ctest label
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
JOBS=${JOBS:-$(nproc)}
if [ "${SKIP_APT:-0}" != 1 ]; then ./deploy/install-deps.sh; fi
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD" -j"$JOBS"
# Several test processes share the cores: sleeping (not spinning) OpenMP waits avoid starving them.
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
ctest --test-dir "$BUILD" --output-on-failure -j"$JOBS" ${LABEL:+-L "$LABEL"} --timeout 600
# The validation and renderer scripts must not rot: run them on a tiny scene.
if [ -x validation/run_validation.sh ]; then validation/run_validation.sh --tiny --build "$BUILD"; fi
