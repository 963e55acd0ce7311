#!/bin/sh
# A fresh `grancyl run` into a directory an earlier attempt wrote to (another scene, its
# checkpoints gone): the snapshot file must describe the new run. It once kept the old file's
# particle set, box and parameters (and with fewer grains the run failed outright).
set -eu
bin=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
. "$(dirname "$0")/tiny_scene.sh"
snapshots() { printf '[output]\nsnapshot_every = 1\nsample_interval = 0.005\n'; }
{ tiny_scene first 100; snapshots; } > "$d/a.toml"
{ tiny_scene second 150 | sed 's/diameter = 10.0/diameter = 12.0/;s/length = 8.0/length = 9.0/'
  snapshots; } > "$d/b.toml"
{ tiny_scene third 60; snapshots; } > "$d/c.toml"
"$bin" run "$d/a.toml" --out "$d/o" > "$d/log" 2>&1
rm -rf "$d/o/checkpoints"
"$bin" run "$d/b.toml" --out "$d/o" > "$d/log" 2>&1
"$bin" analyze "$d/o/snapshots.h5" > "$d/info"
grep -q '^# particles	150$' "$d/info" || { echo "snapshots do not hold the new run's 150 grains:" >&2; cat "$d/info" >&2; exit 1; }
grep -q '^# drum	D = 12	L = 9' "$d/info" || { echo "snapshots keep the old drum:" >&2; cat "$d/info" >&2; exit 1; }
rm -rf "$d/o/checkpoints"
"$bin" run "$d/c.toml" --out "$d/o" > "$d/log" 2>&1 || { echo "a fresh run with fewer grains failed:" >&2; cat "$d/log" >&2; exit 1; }
"$bin" analyze "$d/o/snapshots.h5" | grep -q '^# particles	60$'
echo "a fresh run's snapshot file holds its own grains and drum"
