#!/bin/sh
# Configures, builds and (optionally) tests and installs grancyl. deploy/Dockerfile and CI both
# run this script, so what the container does is what CI tests.
#
#   deploy/build.sh [options] [-- extra cmake configure arguments]
# Options (environment variable in brackets):
#   --build-dir DIR    build directory [BUILD_DIR, default build]
#   --type TYPE        CMAKE_BUILD_TYPE [BUILD_TYPE, default Release]
#   --prefix DIR       install prefix [PREFIX, default /usr/local]
#   -j N, --jobs N     parallel build jobs [JOBS, default nproc]
#   --no-tests         do not build the test suite (GRANCYL_BUILD_TESTS=OFF) [TESTS=0]
#   --no-bench         do not build the benchmarks (GRANCYL_BUILD_BENCH=OFF) [BENCH=0]
#   --test             run ctest after building (needs the tests) [RUN_TESTS=1]
#   --test-label RE    with --test, only tests whose label matches RE (e.g. unit) [TEST_LABEL]
#   --no-install       stop after the build (and the tests) [INSTALL=0]
#   --dry-run          print the commands, run nothing
#   -h, --help         this text
# Run it from anywhere: it works on the source tree it lives in.
set -eu

here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/.." && pwd)
BUILD_DIR=${BUILD_DIR:-build}
BUILD_TYPE=${BUILD_TYPE:-Release}
PREFIX=${PREFIX:-/usr/local}
JOBS=${JOBS:-$(nproc 2>/dev/null || echo 2)}
TESTS=${TESTS:-1}
BENCH=${BENCH:-1}
RUN_TESTS=${RUN_TESTS:-0}
TEST_LABEL=${TEST_LABEL:-}
INSTALL=${INSTALL:-1}
dry=0

usage() { sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; }
need_arg() { [ $# -ge 2 ] || { echo "build.sh: $1 needs a value" >&2; exit 2; }; }
while [ $# -gt 0 ]; do
  case "$1" in
    --build-dir) need_arg "$@"; BUILD_DIR=$2; shift ;;
    --type) need_arg "$@"; BUILD_TYPE=$2; shift ;;
    --prefix) need_arg "$@"; PREFIX=$2; shift ;;
    -j|--jobs) need_arg "$@"; JOBS=$2; shift ;;
    -j*) JOBS=${1#-j} ;;
    --no-tests) TESTS=0 ;;
    --no-bench) BENCH=0 ;;
    --test) RUN_TESTS=1 ;;
    --test-label) need_arg "$@"; TEST_LABEL=$2; shift ;;
    --no-install) INSTALL=0 ;;
    --dry-run) dry=1 ;;
    -h|--help) usage; exit 0 ;;
    --) shift; break ;;
    *) echo "build.sh: unknown option $1 (try --help)" >&2; exit 2 ;;
  esac
  shift
done
case "$JOBS" in ''|*[!0-9]*) echo "build.sh: --jobs must be a number" >&2; exit 2 ;; esac
if [ "$RUN_TESTS" = 1 ] && [ "$TESTS" = 0 ]; then
  echo "build.sh: --test needs the tests (drop --no-tests)" >&2
  exit 2
fi
onoff() { if [ "$1" = 1 ]; then echo ON; else echo OFF; fi; }

# A relative build dir is taken relative to the source tree, wherever the script is run from.
case "$BUILD_DIR" in /*) ;; *) BUILD_DIR=$src/$BUILD_DIR ;; esac

run() {
  echo "build.sh: + $*"
  [ "$dry" = 1 ] || "$@"
}

run cmake -S "$src" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE="$BUILD_TYPE" \
  -DGRANCYL_BUILD_TESTS="$(onoff "$TESTS")" -DGRANCYL_BUILD_BENCH="$(onoff "$BENCH")" "$@"
run cmake --build "$BUILD_DIR" -j"$JOBS"
if [ "$RUN_TESTS" = 1 ]; then
  if [ -n "$TEST_LABEL" ]; then
    run ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$JOBS" -L "$TEST_LABEL"
  else
    run ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$JOBS"
  fi
fi
if [ "$INSTALL" = 1 ]; then
  run cmake --install "$BUILD_DIR" --prefix "$PREFIX"
  echo "build.sh: installed into $PREFIX (binaries in $PREFIX/bin)"
fi
