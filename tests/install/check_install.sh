#!/usr/bin/env bash
# cmake --install into a temporary prefix, then build and run a consumer project against the
# exported package (find_package(grancyl)). Usage: check_install.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1 src=$2
work=$(mktemp -d /tmp/grancyl-install.XXXXXX)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
for f in bin/grancyl bin/grancyld bin/grancyl-client lib/cmake/grancyl/grancylConfig.cmake \
         include/grancyl/simulation.hpp; do
  [ -e "$work/prefix/$f" ] || { echo "missing in the install: $f" >&2; exit 1; }
done
cmake -S "$src/tests/install/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/configure.log" || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/consumer" > "$work/build.log" || { cat "$work/build.log"; exit 1; }
"$work/consumer/consumer"
"$work/consumer/formats_consumer" "$work"
