#!/bin/sh
# Every program and script a user may run answers --help: exit 0, a text that names it, and
# nothing else done (a script that took --help for an argument could start a build or an
# apt-get). Scripts are found by their .sh name directly in the user-facing directories, so a new
# one is covered without being listed here; they must handle -h|--help before doing anything.
#   tests/everything_takes_help.sh SOURCE_DIR [PROGRAM...]
set -eu
src=$1
shift
fail=0
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
check() {  # $1 = what to report, $2 = name the text must contain, then the command
  what=$1 name=$2
  shift 2
  rc=0
  (cd "$d" && timeout 30 "$@" --help) > "$d/out" 2>&1 || rc=$?
  if [ "$rc" -ne 0 ]; then
    echo "$what --help: exit $rc"; sed -n 1,5p "$d/out"; fail=1
  elif ! grep -q -- "$name" "$d/out"; then
    echo "$what --help does not name $name:"; sed -n 1,5p "$d/out"; fail=1
  fi
}
for script in "$src"/bench/*.sh "$src"/deploy/*.sh "$src"/fuzz/*.sh "$src"/scripts/*.sh \
              "$src"/validation/*.sh; do
  [ -e "$script" ] || continue
  rel=${script#"$src"/}
  base=$(basename "$script" .sh)
  # Statically first: one that does not look for --help is not run with it.
  if ! grep -q -- '--help' "$script"; then
    echo "$rel: does not handle --help"; fail=1; continue
  fi
  check "$rel" "$base" bash "$script"
done
for program in "$@"; do
  [ -n "$program" ] || continue  # a program this build leaves out
  name=$(basename "$program")
  # Absolute: check runs it from the scratch directory.
  check "$name" "$name" "$(cd "$(dirname "$program")" && pwd)/$name"
done
[ "$fail" -eq 0 ] && echo ok
exit "$fail"
