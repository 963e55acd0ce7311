#!/bin/sh
# `grancyl run` stopped from outside: SIGINT (Ctrl-C), SIGTERM (kill, a batch system's time
# limit) and SIGHUP (a closed terminal) each pause the run with a checkpoint where it stopped,
# exit 0, and the same command goes on from there. Under nohup (SIGHUP ignored) a hangup
# leaves the run going.
set -eu
bin=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
. "$(dirname "$0")/tiny_scene.sh"
tiny_scene stop 60 | sed 's/^revolutions = .*/revolutions = 1000.0/' > "$d/scene.toml"

fail() {
  echo "$*" >&2
  exit 1
}

# start NAME [WRAPPER...]: a run in the background, once it has printed three samples.
start() {
  out=$d/$1
  shift
  "$@" "$bin" run "$d/scene.toml" --out "$out" > "$out.log" 2> "$out.err" &
  pid=$!
  i=0
  while :; do
    n=$(grep -c '^rev' "$out.log" 2> /dev/null) || n=0
    [ "$n" -ge 3 ] && break
    i=$((i + 1))
    [ $i -le 600 ] || fail "no samples from $out"
    sleep 0.1
  done
}

# The run in $out paused: its own lines say so, and its newest checkpoint is no earlier than
# the last sample it printed (the interval checkpoints are 50 revolutions apart).
check_paused() {
  grep -q '^# paused at revolution' "$out.log" || fail "$1: no pause line"
  grep -q 'pausing: writing a checkpoint' "$out.err" || fail "$1: no note on stderr"
  newest=$(ls "$out/checkpoints" | sort | tail -n 1)
  [ -n "$newest" ] || fail "$1: no checkpoint"
  step=$(echo "$newest" | sed 's/[^0-9]//g; s/^0*//')
  sampled=$(grep '^rev' "$out.log" | tail -n 1 | awk '{print $4}')
  [ "${step:-0}" -ge "$sampled" ] || fail "$1: checkpoint at step $step, before step $sampled"
}

for sig in INT TERM HUP; do
  start "$sig"
  kill -s "$sig" "$pid"
  rc=0
  wait "$pid" || rc=$?
  [ $rc -eq 0 ] || fail "SIG$sig: exit $rc, not 0 (paused): $(cat "$out.err")"
  check_paused "SIG$sig"
  # The same command goes on from the pause's checkpoint.
  "$bin" run "$d/scene.toml" --out "$out" --revolutions 0.01 > "$out.again" 2>&1
  grep -q "^# resumed from .*$newest" "$out.again" || fail "SIG$sig: not resumed: $(cat "$out.again")"
done

# nohup: the hangup is ignored and the run goes on, until a TERM pauses it.
start nohup nohup
kill -s HUP "$pid"
sleep 1
kill -0 "$pid" 2> /dev/null || fail "a hangup under nohup stopped the run"
! grep -q 'pausing' "$out.err" || fail "a hangup under nohup paused the run"
kill -s TERM "$pid"
wait "$pid"
check_paused "nohup, then SIGTERM"
