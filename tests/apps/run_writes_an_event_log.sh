#!/bin/sh
# `grancyl run` keeps <out>/events.log: a line for each process (build, threads, plan), each
# event of the run (started or resumed, checkpoints, finished) and each exit with its wall
# time, appended across resumes so the earlier lines stay as they were.
set -eu
bin=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
. "$(dirname "$0")/tiny_scene.sh"
fail() {
  echo "$*" >&2
  exit 1
}
tiny_scene logged 60 > "$d/scene.toml"
"$bin" run "$d/scene.toml" --out "$d/run" > /dev/null
log=$d/run/events.log
[ -f "$log" ] || fail "no events.log"
head -n 1 "$log" | grep -q '^# time (UTC)' || fail "no header line: $(head -n 1 "$log")"
# One kind per line, in this order, for a fresh run that finishes (the tiny scene turns fast
# enough for a Froude-number warning, logged too).
kinds=$(awk 'NR > 1 {print $4}' "$log" | tr '\n' ' ')
[ "$kinds" = "process warning started checkpoint finished exit " ] || fail "fresh run logged: $kinds"
grep -q ' process .*threads 1; .*plan 0.02 revolutions' "$log" || fail "no process line"
grep -Eq ' exit +finished after [0-9.]+ s of wall time' "$log" || fail "no exit line"
# Every event line starts with an ISO 8601 UTC time.
! tail -n +2 "$log" | grep -Ev '^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}Z ' ||
  fail "a line without its time"
cp "$log" "$d/first"
"$bin" run "$d/scene.toml" --out "$d/run" --revolutions 0.04 > /dev/null
n=$(wc -l < "$d/first")
head -n "$n" "$log" | cmp -s - "$d/first" || fail "the resume rewrote the earlier lines"
kinds=$(awk -v n="$n" 'NR > n {print $4}' "$log" | tr '\n' ' ')
[ "$kinds" = "process warning resumed checkpoint finished exit " ] || fail "resume logged: $kinds"
# A run that cannot start (its checkpoints are of another gamma_n) logs its error and exit too.
sed 's/^\[fill\]$/[forces]\ngamma_n = 4.0\n[fill]/' "$d/scene.toml" > "$d/other.toml"
grep -q 'gamma_n = 4' "$d/other.toml" || fail "could not write the changed scene"
n=$(wc -l < "$log")
rc=0
"$bin" run "$d/other.toml" --out "$d/run" > /dev/null 2>&1 || rc=$?
[ $rc -eq 1 ] || fail "a run whose checkpoints do not match: exit $rc, not 1"
kinds=$(awk -v n="$n" 'NR > n {print $4}' "$log" | tr '\n' ' ')
[ "$kinds" = "process warning error exit " ] || fail "a run that cannot start logged: $kinds"
tail -n 1 "$log" | grep -Eq ' - +- +exit +failed after ' || fail "no failed exit: $(tail -n 1 "$log")"
tail -n 2 "$log" | grep -q 'error .*gamma_n' || fail "the error does not name gamma_n: $(tail -n 2 "$log")"
