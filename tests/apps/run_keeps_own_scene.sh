#!/bin/sh
# `grancyl run DIR/scene.toml --out DIR`: the run writes its canonical scene to DIR/scene.toml,
# the very file given. The user's own text, comments and all, must survive as scene.toml.orig
# (it was once overwritten).
set -eu
bin=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
. "$(dirname "$0")/tiny_scene.sh"
{ echo '# my notes on this run'; tiny_scene own 100; } > "$d/scene.toml"
cp "$d/scene.toml" "$d/mine"
"$bin" run "$d/scene.toml" --out "$d" > "$d/log"
cmp "$d/mine" "$d/scene.toml.orig"
if grep -q 'my notes' "$d/scene.toml"; then
  echo "scene.toml was not rewritten in canonical form" >&2
  exit 1
fi
# Edited again (a comment added to the canonical text) and rerun: a second copy, the first kept.
{ echo '# second thoughts'; cat "$d/scene.toml"; } > "$d/edited"
cp "$d/edited" "$d/scene.toml"
"$bin" run "$d/scene.toml" --out "$d" > "$d/log2"
cmp "$d/mine" "$d/scene.toml.orig"
cmp "$d/edited" "$d/scene.toml.orig.2"
# An older grancyl's canonical text (without lines the current one adds) is the tool's own,
# not the user's: no third copy.
grep -v '^wall = \|^# big_fraction unset' "$d/scene.toml" > "$d/older"
cp "$d/older" "$d/scene.toml"
"$bin" run "$d/scene.toml" --out "$d" > "$d/log3"
if [ -e "$d/scene.toml.orig.3" ]; then
  echo "an older canonical scene text was kept as the user's (scene.toml.orig.3)" >&2
  exit 1
fi
echo "kept as scene.toml.orig and .orig.2; scene.toml is canonical"
