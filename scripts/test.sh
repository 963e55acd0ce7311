#!/usr/bin/env bash
# Installs what is needed (Debian 12, apt-get), builds, and runs the whole test suite:
# ctest (labels unit and integration), the deployment check (what the container does, without
# Docker) and the validation script on a tiny scene.
#   ./scripts/test.sh              everything CI runs
#   LABEL=unit ./scripts/test.sh   one ctest label only, no deployment check
set -euo pipefail
case "${1:-}" in -h|--help) sed -n "2,6p" "$0" | sed "s/^# \{0,1\}//"; exit 0 ;; esac
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
JOBS=${JOBS:-$(nproc)}
if [ "${SKIP_APT:-0}" != 1 ]; then ./deploy/install-deps.sh; fi
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DGRANCYL_BUILD_TESTS=ON -DGRANCYL_BUILD_BENCH=ON
cmake --build "$BUILD" -j"$JOBS"
# Several test processes share the cores: sleeping (not spinning) OpenMP waits avoid starving them.
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
ctest --test-dir "$BUILD" --output-on-failure -j"$JOBS" ${LABEL:+-L "$LABEL"} --timeout 600
[ -n "${LABEL:-}" ] && exit 0
# The validation report script must not rot: run it on a tiny scene.
if [ -x validation/run_validation.sh ]; then
  validation/run_validation.sh --tiny --build "$BUILD"
  validation/run_validation.sh sensitivity --tiny --build "$BUILD"
fi
# What the container does: install into a temporary prefix, run the installed daemon and client.
SKIP_APT=1 BUILD_DIR="$BUILD" JOBS="$JOBS" TESTS=0 ./deploy/ci-deploy-check.sh
# Leave the build directory configured for the tests again.
cmake -S . -B "$BUILD" -DGRANCYL_BUILD_TESTS=ON -DGRANCYL_BUILD_BENCH=ON > /dev/null
