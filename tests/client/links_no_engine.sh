#!/bin/sh
# The client links no engine code (the brief's layering: engine -> server; the client talks
# through the proto and uses only the analysis and the file formats). Fails if the binary
# holds any of the engine's physics, scene checking or simulation symbols.
set -eu
bin="$1"
if ! command -v nm >/dev/null 2>&1; then
  echo "nm (binutils) is needed to inspect $bin" >&2
  exit 1
fi
# And the check looks where the symbols would be: the analysis code it does use is there.
nm -C "$bin" 2>/dev/null | grep -q ' T grancyl::axial_segregation' || {
  echo "no grancyl::axial_segregation in $bin: stripped, or not the client; skipped" >&2
  exit 77
}
found=$(nm -C "$bin" | grep -E ' [TtWw] grancyl::(Simulation|spring_dashpot|derive|validate_scene|parse_scene|scene_to_toml|fill_density|RunDriver|detail::pair_kernel|detail::NeighbourList|io::write_checkpoint|io::read_checkpoint)' || true)
if [ -n "$found" ]; then
  echo "grancyl-client links engine code:" >&2
  echo "$found" | head -20 >&2
  exit 1
fi
echo "grancyl-client: no engine symbols"
