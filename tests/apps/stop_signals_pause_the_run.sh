#!/bin/sh
# `grancyl run` stopped from outside: SIGINT (Ctrl-C), SIGTERM (kill, a batch system's time
# limit) and SIGHUP (a closed terminal) each pause the run with a checkpoint where it stopped,
# then end the process as the signal would (exit status 128 + n), and the same command goes on
# from there. Under nohup (SIGHUP ignored) a hangup leaves the run going.
set -eu
bin=$1
shim=${2:-}  # tests/server/fail_writes.c, if built: makes the pause's checkpoint fail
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
  grep -q 'pausing, writing a checkpoint' "$out.err" || fail "$1: no note on stderr"
  newest=$(ls "$out/checkpoints" | sort | tail -n 1)
  [ -n "$newest" ] || fail "$1: no checkpoint"
  step=$(echo "$newest" | sed 's/^ckpt-0*//; s/\.h5$//')
  sampled=$(grep '^rev' "$out.log" | tail -n 1 | awk '{print $4}')
  [ "${step:-0}" -ge "$sampled" ] || fail "$1: checkpoint at step $step, before step $sampled"
  grep -Eq " exit +paused after SIG$2 " "$out/events.log" || fail "$1: events.log: $(tail -n 1 "$out/events.log")"
}

for sig in INT:130 TERM:143 HUP:129; do
  want=${sig#*:}
  sig=${sig%:*}
  # SIGHUP as it is by default, even when this test itself runs under nohup.
  start "$sig" env --default-signal=HUP
  kill -s "$sig" "$pid"
  rc=0
  wait "$pid" || rc=$?
  [ $rc -eq "$want" ] || fail "SIG$sig: exit $rc, not $want (128 + the signal): $(cat "$out.err")"
  check_paused "SIG$sig" "$sig"
  # The same command goes on from the pause's checkpoint.
  "$bin" run "$d/scene.toml" --out "$out" --revolutions 0.01 > "$out.again" 2>&1
  grep -q "^# resumed from .*$newest" "$out.again" || fail "SIG$sig: not resumed: $(cat "$out.again")"
done

# Into a pipe (`grancyl run ... | tee log`) whose reader the same signal ends: the writes
# into the closed pipe must not kill the run (SIGPIPE) before its checkpoint.
out=$d/pipe
mkfifo "$out.fifo"
cat "$out.fifo" > "$out.log" &
reader=$!
env --default-signal=HUP "$bin" run "$d/scene.toml" --out "$out" > "$out.fifo" 2> "$out.err" &
pid=$!
i=0
until [ "$(grep -c '^rev' "$out.log" 2> /dev/null || true)" -ge 3 ]; do
  i=$((i + 1))
  [ $i -le 600 ] || fail "no samples through the pipe"
  sleep 0.1
done
kill -s TERM "$reader" "$pid"
rc=0
wait "$pid" || rc=$?
[ $rc -eq 143 ] || fail "into a closed pipe: exit $rc, not 143 (141 is SIGPIPE)"
grep -q 'pausing, writing a checkpoint' "$out.err" || fail "into a closed pipe: no note"
grep -Eq " exit +paused after SIGTERM " "$out/events.log" || fail "into a closed pipe: not paused"

# nohup: the hangup is ignored and the run goes on, until a TERM pauses it.
start nohup nohup
kill -s HUP "$pid"
sleep 1
kill -0 "$pid" 2> /dev/null || fail "a hangup under nohup stopped the run"
! grep -q 'pausing' "$out.err" || fail "a hangup under nohup paused the run"
kill -s TERM "$pid"
rc=0
wait "$pid" || rc=$?
[ $rc -eq 143 ] || fail "nohup, then SIGTERM: exit $rc, not 143"
check_paused "nohup, then SIGTERM" TERM

# A pause whose checkpoint cannot be written (a full disk) is a failure, exit 1, not the
# signal's status: a script must not take it for a clean stop.
if [ -n "$shim" ]; then
  echo "28 -1 .h5.tmp" > "$d/fail-writes"
  start full env --default-signal=HUP LD_PRELOAD="$shim" GRANCYL_FAIL_WRITES="$d/fail-writes"
  kill -s TERM "$pid"
  rc=0
  wait "$pid" || rc=$?
  [ $rc -eq 1 ] || fail "a pause whose checkpoint failed: exit $rc, not 1: $(cat "$out.err")"
  grep -q 'No space left' "$out.err" || fail "no write error reported: $(cat "$out.err")"
fi
