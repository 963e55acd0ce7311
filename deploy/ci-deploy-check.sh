#!/bin/bash
# Tests what the container (deploy/Dockerfile) does, without Docker: installs the packages with
# deploy/install-deps.sh, builds and installs with deploy/build.sh into a temporary prefix,
# checks that the runtime package list covers the installed binaries, then runs the installed
# grancyld the way the image does (as PID 1 of its own PID namespace when it can) on 127.0.0.1
# with a temporary data directory and drives it with the installed grancyl-client:
#   health, submit a tiny scene and wait for it, fetch its files, start a longer run, SIGTERM
#   (runs checkpoint, exit status 0), restart on the same data dir (the run is recovered),
#   cancel, SIGTERM again.
# Also `systemd-analyze verify`s deploy/grancyld.service when systemd-analyze exists.
# Loopback traffic only; every step has a time limit. Exit status 0 when everything passed.
#   deploy/ci-deploy-check.sh      (no arguments; settings in the environment)
#
# Environment:
#   SKIP_APT=1        do not run install-deps.sh (the packages are already there)
#   SKIP_BUILD=1      do not build; test the installation in PREFIX (which must be set)
#   PREFIX=DIR        install here (default: a directory under the temporary work dir)
#   BUILD_DIR=DIR     build directory (default build-deploy, relative to the source tree)
#   JOBS=N            build jobs (default 2)
#   TESTS=1           also build and run the unit tests (ctest -L unit) before installing
#   PID1=0            do not run grancyld as PID 1 in a new PID namespace (default: when root
#                     and unshare works)
#   STRICT_HEALTH=1   fail when grancyl-client has no `health` command (default: warn and
#                     check with `list`)
#   KEEP=1            keep the temporary work dir (logs, data dir) for inspection
set -euo pipefail
case "${1:-}" in -h|--help) sed -n "2,25p" "$0" | sed "s/^# \{0,1\}//"; exit 0 ;; esac

here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/.." && pwd)
JOBS=${JOBS:-2}
BUILD_DIR=${BUILD_DIR:-build-deploy}
work=$(mktemp -d "${TMPDIR:-/tmp}/grancyl-deploy-check.XXXXXX")
PREFIX=${PREFIX:-$work/prefix}
data=$work/data
log=$work/grancyld.log
daemon_pid=
wrapper_pid=

step() { echo; echo "==== ci-deploy-check: $*"; }
info() { echo "ci-deploy-check: $*"; }
fail() {
  echo "ci-deploy-check: FAIL: $*" >&2
  if [ -s "$log" ]; then
    echo "---- last lines of $log" >&2
    tail -n 40 "$log" >&2
  fi
  exit 1
}

cleanup() {
  local rc=$?
  for p in $daemon_pid $wrapper_pid; do
    if kill -0 "$p" 2>/dev/null; then kill -KILL "$p" 2>/dev/null || true; fi
  done
  if [ "${KEEP:-0}" = 1 ] || [ $rc -ne 0 ]; then
    info "work dir kept: $work"
  else
    rm -rf "$work"
  fi
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# ---- packages and build ----------------------------------------------------------------
if [ "${SKIP_APT:-0}" != 1 ]; then
  step "install-deps.sh"
  timeout 1800 "$here/install-deps.sh" || fail "install-deps.sh failed"
fi

if [ "${SKIP_BUILD:-0}" != 1 ]; then
  step "build.sh into $PREFIX"
  args=(--build-dir "$BUILD_DIR" --prefix "$PREFIX" --jobs "$JOBS" --no-bench)
  if [ "${TESTS:-0}" = 1 ]; then args+=(--test --test-label unit); else args+=(--no-tests); fi
  timeout 5400 "$here/build.sh" "${args[@]}" || fail "build.sh failed"
elif [ "$PREFIX" = "$work/prefix" ]; then
  fail "SKIP_BUILD=1 needs PREFIX (an existing installation)"
fi

bin=$PREFIX/bin
client=$bin/grancyl-client
grancyld=$bin/grancyld

step "installed files"
for b in grancyld grancyl-client grancyl; do
  [ -x "$bin/$b" ] || fail "$bin/$b is not installed"
  timeout 20 "$bin/$b" --help >/dev/null || fail "$b --help failed"
  info "$bin/$b ok"
done
timeout 60 "$bin/grancyl" validate "$src/examples/quick.toml" >/dev/null ||
  fail "grancyl validate examples/quick.toml failed"

# ---- the runtime packages of the image's second stage cover what the binaries load -----
step "runtime libraries vs install-deps.sh --runtime"
runtime=$("$here/install-deps.sh" --runtime --print)
closure=$(apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts \
  --no-breaks --no-replaces --no-enhances $runtime 2>/dev/null | grep -v '^[ <]' | sort -u)
# apt-cache answers from apt's package lists: without them (a box whose lists were cleaned)
# every library would read as missing from the runtime list.
[ -n "$closure" ] || fail "apt-cache knows none of the runtime packages: apt's package lists \
are empty; run apt-get update (or deploy/install-deps.sh --update) first"
# Every library the three programs load, once, with the path dpkg knows it by (ldd may print
# /lib/... for a file that a package ships as /usr/lib/..., or the other way round).
for b in grancyld grancyl-client grancyl; do
  if ldd "$bin/$b" | grep 'not found' >&2; then fail "$b: shared libraries not found"; fi
done
libs=$(for b in grancyld grancyl-client grancyl; do
         ldd "$bin/$b" | awk '$3 ~ /^\// {print $3}'
       done | sort -u)
candidates() {  # candidates LIB: the paths LIB may have in dpkg's database
  echo "$1"
  case "$1" in /usr/*) echo "${1#/usr}" ;; *) echo "/usr$1" ;; esac
  readlink -f "$1"
}
# One dpkg-query for all of them (each call takes about a second): "pkg[:arch][, ...]: path".
owners=$(for l in $libs; do candidates "$l"; done | sort -u | xargs -r dpkg -S 2>/dev/null || true)
bad=0
for lib in $libs; do
  pkg=
  for c in $(candidates "$lib"); do
    pkg=$(awk -v p="$c" 'index($0, ": " p) && substr($0, length($0) - length(p) + 1) == p {
            sub(/: .*/, ""); sub(/:[a-z0-9]+$/, ""); sub(/,.*/, ""); print; exit }' <<<"$owners")
    [ -n "$pkg" ] && break
  done
  if [ -z "$pkg" ]; then
    echo "ci-deploy-check: $lib is loaded but no Debian package ships it" >&2
    bad=1
  elif ! grep -qx "$pkg" <<<"$closure"; then
    echo "ci-deploy-check: $pkg ($lib) is needed: add it to RUNTIME_PACKAGES in install-deps.sh" >&2
    bad=1
  fi
done
[ $bad = 0 ] || fail "the runtime image would miss libraries"
info "every library the binaries load comes with install-deps.sh --runtime"

# ---- the daemon ------------------------------------------------------------------------
use_pid1=0
if [ "${PID1:-auto}" != 0 ] && [ "$(id -u)" = 0 ] &&
   timeout 10 unshare --pid --fork --kill-child true 2>/dev/null; then
  use_pid1=1
fi

start_daemon() {  # start_daemon: grancyld as the image runs it, on a free loopback port
  rm -f "$work/port"
  local cmd=("$grancyld" --config "$here/grancyld.example.toml" --listen 127.0.0.1:0
             --data-dir "$data" --port-file "$work/port" --max-concurrent-runs 1
             --threads-per-run 1 --shutdown-timeout 60 --log-level info)
  if [ $use_pid1 = 1 ]; then
    unshare --pid --fork --kill-child "${cmd[@]}" >>"$log" 2>&1 &
    wrapper_pid=$!
    daemon_pid=
    for _ in $(seq 50); do
      daemon_pid=$(cat "/proc/$wrapper_pid/task/$wrapper_pid/children" 2>/dev/null | awk '{print $1}')
      [ -n "$daemon_pid" ] && break
      sleep 0.1
    done
    [ -n "$daemon_pid" ] || fail "grancyld did not start under unshare"
  else
    "${cmd[@]}" >>"$log" 2>&1 &
    daemon_pid=$!
    wrapper_pid=
  fi
  for _ in $(seq 300); do   # 30 s
    [ -s "$work/port" ] && break
    kill -0 "$daemon_pid" 2>/dev/null || fail "grancyld exited while starting"
    sleep 0.1
  done
  [ -s "$work/port" ] || fail "grancyld did not write its port file within 30 s"
  port=$(cat "$work/port")
  server=127.0.0.1:$port
  info "grancyld pid $daemon_pid$([ $use_pid1 = 1 ] && echo ' (PID 1 of its namespace)') serving on $server"
}

stop_daemon() {  # stop_daemon: SIGTERM, as docker stop and systemctl stop send; exit 0 in 90 s
  kill -TERM "$daemon_pid" || fail "cannot signal grancyld"
  local waited=0 rc
  while kill -0 "$daemon_pid" 2>/dev/null; do
    # As PID 1 the daemon is not our child; wait for the unshare wrapper instead.
    if [ $use_pid1 = 1 ] && ! kill -0 "$wrapper_pid" 2>/dev/null; then break; fi
    [ $waited -lt 900 ] || fail "grancyld did not exit within 90 s of SIGTERM"
    sleep 0.1
    waited=$((waited + 1))
  done
  if [ $use_pid1 = 1 ]; then wait "$wrapper_pid" && rc=0 || rc=$?; else wait "$daemon_pid" && rc=0 || rc=$?; fi
  daemon_pid='' wrapper_pid=''
  [ "$rc" = 0 ] || fail "grancyld exited with status $rc after SIGTERM (want 0)"
  info "grancyld stopped on SIGTERM with status 0"
}

gc() { timeout 60 "$client" --server "$server" --timeout 10 "$@"; }

state_of() {  # state_of RUN: the run's state, lower case (finished, running, ...)
  { gc --json status "$1" || true; } | grep -o '"state": *"[A-Za-z_]*"' | head -n1 |
    sed 's/.*"\([A-Za-z_]*\)"$/\1/; s/^RUN_STATE_//' | tr 'A-Z' 'a-z' || true
}

check_health() {
  if timeout 10 "$client" --help 2>/dev/null | grep -Eq '^ +health( |$)'; then
    gc health || fail "grancyl-client health failed (the image's HEALTHCHECK would fail)"
    info "grpc.health.v1: serving"
  elif [ "${STRICT_HEALTH:-0}" = 1 ]; then
    fail "grancyl-client has no health command; deploy/Dockerfile's HEALTHCHECK needs it"
  else
    info "WARNING: grancyl-client has no 'health' command yet; deploy/Dockerfile's HEALTHCHECK"
    info "WARNING: uses it. Checking that the server answers with 'list' instead."
    gc list >/dev/null || fail "grancyl-client list failed"
  fi
}

mkdir -p "$data"
step "start grancyld (loopback, temporary data dir $data)"
start_daemon
check_health

step "submit a tiny scene and wait for it"
scene=$work/tiny.toml
sed -e 's/^name = .*/name = "ci-deploy-check"/' -e 's/^revolutions = .*/revolutions = 0.25/' \
    -e 's/^sample_interval = .*/sample_interval = 0.05/' "$src/examples/quick.toml" >"$scene"
grep -q '^revolutions = 0.25$' "$scene" || fail "could not shorten examples/quick.toml"
timeout 600 "$client" --server "$server" --timeout 30 submit "$scene" --id ci-tiny --wait ||
  fail "submit --wait of the tiny scene failed"
st=$(state_of ci-tiny)
[ "$st" = finished ] || fail "run ci-tiny is '$st', want finished"
info "run ci-tiny finished"

step "fetch the run's files"
timeout 120 "$client" --server "$server" --timeout 30 fetch ci-tiny -o "$work/fetched" ||
  fail "fetch failed"
n=$(find "$work/fetched" -type f | wc -l)
[ "$n" -gt 0 ] || fail "fetch wrote no files"
info "fetched $n file(s): $(cd "$work/fetched" && find . -type f | sed 's|^\./||' | sort | head -n 8 | tr '\n' ' ')"

step "SIGTERM with a run in progress"
gc submit "$src/examples/quick.toml" --id ci-long --start >/dev/null || fail "submit ci-long failed"
for _ in $(seq 120); do   # up to 60 s to get going
  st=$(state_of ci-long)
  [ "$st" = running ] && break
  sleep 0.5
done
[ "$st" = running ] || fail "run ci-long is '$st', want running"
sleep 2
stop_daemon

step "restart on the same data dir"
start_daemon
check_health
st=$(state_of ci-tiny)
[ "$st" = finished ] || fail "after restart run ci-tiny is '$st', want finished"
st=$(state_of ci-long)
case "$st" in
  running|queued|interrupted|paused) info "after restart run ci-long is $st" ;;
  *) fail "after restart run ci-long is '$st', want it recovered" ;;
esac
gc cancel ci-long >/dev/null || fail "cancel ci-long failed"
stop_daemon

# ---- the systemd unit ------------------------------------------------------------------
if command -v systemd-analyze >/dev/null 2>&1; then
  step "systemd-analyze verify deploy/grancyld.service"
  # The unit names /usr/local/bin/grancyld; verify a copy that points at this installation.
  sed "s|/usr/local/bin/grancyld|$grancyld|" "$here/grancyld.service" >"$work/grancyld.service"
  timeout 60 systemd-analyze verify "$work/grancyld.service" || fail "systemd-analyze verify failed"
  info "unit ok"
else
  info "no systemd-analyze here; unit not verified"
fi

step "all deploy checks passed"
