#!/bin/sh
# `grancyl validate` on a scene that starts from a file checks the file and counts its grains
# as the run will (it once said "valid" for a missing file and N = 0 for a present one), and
# says which key and line of the scene a file that cannot be loaded comes from; a
# missing scene file is a usage error, exit 2 (CLI11's own code was 105), and so is a
# negative --threads (once ignored without a word).
set -eu
bin=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
. "$(dirname "$0")/tiny_scene.sh"
tiny_scene tiny 120 > "$d/tiny.toml"
"$bin" run "$d/tiny.toml" --out "$d/run" > "$d/run.log"
ckpt=$(ls "$d"/run/checkpoints/*.h5 | tail -n 1)
# The same scene started from a file (printf, not sed, for the two new lines: portable).
from_scene() {
  grep -v '^n = 120' "$d/tiny.toml"
  printf 'initial = "file"\nfrom_file = "%s"\n' "$1"
}
from_scene "$ckpt" > "$d/from.toml"
"$bin" validate "$d/from.toml" > "$d/out" 2>&1 || { cat "$d/out"; exit 1; }
grep -q '^  N  *120 ' "$d/out" || { echo "validate does not count the file's 120 grains:"; cat "$d/out"; exit 1; }
from_scene "$d/nothere.h5" > "$d/missing.toml"
rc=0
"$bin" run "$d/missing.toml" --out "$d/run2" > "$d/out" 2>&1 || rc=$?
[ "$rc" -eq 2 ] || { echo "run of a missing from_file: exit $rc, expected 2"; cat "$d/out"; exit 1; }
rc=0
"$bin" validate "$d/missing.toml" > "$d/out" 2>&1 || rc=$?
[ "$rc" -eq 2 ] || { echo "validate of a missing from_file: exit $rc, expected 2"; cat "$d/out"; exit 1; }
# ... names the key and its line, as the errors found when the scene is read do.
line=$(wc -l < "$d/missing.toml" | tr -d ' ')
grep -q "fill.from_file.*no such file (line $line)" "$d/out" ||
  { echo "the error does not name fill.from_file and its line $line:"; cat "$d/out"; exit 1; }
# A file that is there but is no snapshot or checkpoint: the same, for run and validate.
echo "not an HDF5 file" > "$d/text.h5"
from_scene "$d/text.h5" > "$d/text.toml"
for cmd in validate run; do
  rc=0
  if [ "$cmd" = run ]; then set -- --out "$d/run4"; else set --; fi
  "$bin" $cmd "$d/text.toml" "$@" > "$d/out" 2>&1 || rc=$?
  [ "$rc" -eq 2 ] || { echo "$cmd of a text from_file: exit $rc, expected 2"; cat "$d/out"; exit 1; }
  grep -q "fill.from_file: .*not an HDF5 file (line $line)" "$d/out" ||
    { echo "$cmd: the error does not name fill.from_file and its line:"; cat "$d/out"; exit 1; }
done
rc=0
"$bin" validate "$d/no-such-scene.toml" > "$d/out" 2>&1 || rc=$?
[ "$rc" -eq 2 ] || { echo "validate of a missing scene file: exit $rc, expected 2"; exit 1; }
rc=0
"$bin" run "$d/tiny.toml" --out "$d/run3" --threads -3 > "$d/out" 2>&1 || rc=$?
[ "$rc" -eq 2 ] || { echo "run --threads -3: exit $rc, expected 2"; cat "$d/out"; exit 1; }
grep -q -- '--threads' "$d/out" || { echo "the error does not name --threads:"; cat "$d/out"; exit 1; }
[ ! -e "$d/run3" ] || { echo "run --threads -3 started a run"; exit 1; }
echo ok
