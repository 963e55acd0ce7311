#!/bin/sh
# Usage errors of `grancyl` name what was wrong, exit 2: a --particle-mm that is no size (once
# taken, printing "time unit T_MD -nan s" and "inf rpm"), an analyze bin out of the scene
# file's range (once "AnalysisOptions.depth_bin = 0.000000 ...", exit 1, and --axial-bin wider
# than the drum taken), a misspelt command (once "A subcommand is required"); and every
# option's --help says its default (--out's grancyl-out was not said).
set -eu
bin=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
. "$(dirname "$0")/tiny_scene.sh"
tiny_scene tiny 120 > "$d/tiny.toml"  # D = 10, L = 8
fail() {
  echo "$1"
  cat "$d/out"
  exit 1
}
# expect RC TEXT ARGS...: grancyl ARGS exits RC and its output holds TEXT (a fixed string).
expect() {
  want=$1 text=$2
  shift 2
  rc=0
  "$bin" "$@" > "$d/out" 2>&1 || rc=$?
  [ "$rc" -eq "$want" ] || fail "grancyl $*: exit $rc, expected $want:"
  grep -qF -- "$text" "$d/out" || fail "grancyl $*: the output does not say '$text':"
}

for mm in -1 0 nan inf 1e400; do
  expect 2 "--particle-mm: must be a finite size in mm > 0, got $mm" \
    validate "$d/tiny.toml" --particle-mm "$mm"
  if grep -q 'rpm' "$d/out"; then fail "validate --particle-mm $mm printed a rotation rate:"; fi
done
expect 0 "(particle size 3 mm)" validate "$d/tiny.toml" --particle-mm 3
grep -q 'rotation rate  *[0-9.]* rpm' "$d/out" || fail "validate --particle-mm 3 gives no rpm:"

"$bin" run "$d/tiny.toml" --out "$d/run" > "$d/run.log"
ckpt=$(ls "$d"/run/checkpoints/*.h5 | tail -n 1)
expect 2 "error: --radial-bin 1e-09: gives more than 100000 bins across D = 10; allowed range [0.0001, 5]" \
  analyze "$ckpt" --radial-bin 1e-9
expect 2 "error: --axial-bin 100: wider than the drum (L = 8); allowed range [8e-05, 8]" \
  analyze "$ckpt" --axial-bin 100
expect 2 "error: --radial-bin 6: more than half the drum's diameter (D = 10)" \
  analyze "$ckpt" --radial-bin 6
expect 2 "--axial-bin: must be a finite length > 0, got 0" analyze "$ckpt" --axial-bin 0
expect 0 "axial 8" analyze "$ckpt" --axial-bin 8 --radial-bin 5  # the bounds themselves

for word in valdate bogus; do
  expect 2 "grancyl: unknown command '$word'; the commands: run, validate, analyze" \
    "$word" "$d/tiny.toml"
done
expect 2 "grancyl: unknown option '--bogus'" --bogus

# Every option of every command says its default in --help (an entry: its option line and the
# description lines below it).
for cmd in run validate analyze; do
  "$bin" $cmd --help > "$d/out"
  missing=$(awk '
    function done_entry() { if (entry != "" && entry !~ /default/ && entry !~ /--help/) print entry }
    /^  -/ { done_entry(); entry = $0; next }
    /^      / && entry != "" { entry = entry " " $0; next }
    { done_entry(); entry = "" }
    END { done_entry() }' "$d/out")
  [ -z "$missing" ] || fail "grancyl $cmd --help does not say these options' defaults: $missing"
done
"$bin" run --help > "$d/out"
grep -q 'default: grancyl-out' "$d/out" || fail "run --help does not say --out's default:"
echo ok
