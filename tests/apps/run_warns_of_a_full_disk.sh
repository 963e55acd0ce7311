#!/bin/sh
# `grancyl validate` says what a run's files hold at its end, and `grancyl run` warns before it
# starts when they would not fit on the output's disk (it would pause on a full disk part-way):
# here 10^9 revolutions with a frame at every sample, exabytes for any disk.
set -eu
bin=$1
d=$(mktemp -d)
pid=
trap '[ -n "$pid" ] && kill -KILL "$pid" 2>/dev/null; rm -rf "$d"' EXIT
. "$(dirname "$0")/tiny_scene.sh"
fail() {
  echo "$*" >&2
  exit 1
}
tiny_scene small 60 > "$d/small.toml"
printf '[output]\nsample_interval = 0.01\nsnapshot_every = 1\n' >> "$d/small.toml"
"$bin" validate "$d/small.toml" > "$d/validate.out"
# 0.02 revolutions: samples at 0, 0.01 and 0.02, each one a frame; one checkpoint (at the end).
grep -q 'outputs at the end   time series .* (3 samples); snapshots .* (3 frames)' \
  "$d/validate.out" || fail "validate: $(cat "$d/validate.out")"
grep -q 'checkpoints about .* each, 1 kept; about .* in all (.* while writing)' "$d/validate.out" ||
  fail "validate: $(cat "$d/validate.out")"
"$bin" run "$d/small.toml" --out "$d/small" > /dev/null 2> "$d/small.err"
! grep -q 'output:' "$d/small.err" || fail "a small run warned: $(cat "$d/small.err")"

sed 's/^revolutions = 0.02$/revolutions = 1e9/' "$d/small.toml" > "$d/huge.toml"
"$bin" validate "$d/huge.toml" | grep -q '(100000000001 samples)' || fail "validate of 1e9"
"$bin" run "$d/huge.toml" --out "$d/huge" > /dev/null 2> "$d/huge.err" &
pid=$!
for _ in $(seq 1 200); do
  grep -q 'output: the run' "$d/huge.err" && break
  sleep 0.1
done
kill -INT "$pid"
wait "$pid" || true
pid=
grep -q "warning: output: the run's files need about .* by its end .*free: the run pauses when it is full" \
  "$d/huge.err" || fail "no disk warning: $(cat "$d/huge.err")"
grep -q "warning.*output: the run's files" "$d/huge/events.log" || fail "not in events.log"
echo "ok"
