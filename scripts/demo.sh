#!/usr/bin/env bash
# Installs what is needed (Debian 12, apt-get), builds, starts grancyld on loopback, submits the
# quick scene with grancyl-client, shows its progress and writes its plots to ./quick-results.
#   scripts/demo.sh   (environment: SKIP_APT=1 packages installed, BUILD dir, OUT dir, SCENE file)
set -euo pipefail
case "${1:-}" in -h|--help) sed -n "2,4p" "$0" | sed "s/^# \{0,1\}//"; exit 0 ;; esac
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
OUT=${OUT:-quick-results}
SCENE=${SCENE:-examples/quick.toml}
if [ "${SKIP_APT:-0}" != 1 ]; then ./deploy/install-deps.sh; fi
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD" -j"$(nproc)" --target grancyld grancyl-client  # not the test suite

DATA=$(mktemp -d /tmp/grancyl-demo.XXXXXX)
"$BUILD"/server/grancyld --listen 127.0.0.1:0 --port-file "$DATA/port" --data-dir "$DATA" \
  > "$DATA/grancyld.log" 2>&1 &
DAEMON=$!
trap 'kill -TERM $DAEMON 2>/dev/null; wait $DAEMON 2>/dev/null || true' EXIT
for _ in $(seq 100); do [ -s "$DATA/port" ] && break; sleep 0.1; done
[ -s "$DATA/port" ] || { echo "grancyld did not start; see $DATA/grancyld.log" >&2; exit 1; }
CLIENT=("$BUILD"/client/grancyl-client --server "127.0.0.1:$(cat "$DATA/port")")
echo "grancyld is serving on 127.0.0.1:$(cat "$DATA/port") (data in $DATA)"
ID=$("${CLIENT[@]}" submit "$SCENE" --start)
echo "submitted $SCENE as run $ID"
"${CLIENT[@]}" watch "$ID"
mkdir -p "$OUT"
"${CLIENT[@]}" plot "$ID" --out "$OUT"
"${CLIENT[@]}" fetch "$ID" --out "$OUT/files"
if "${CLIENT[@]}" render --help >/dev/null 2>&1; then
  "${CLIENT[@]}" render "$OUT/files/snapshots.h5" --view oblique --out "$OUT/oblique.png"
  "${CLIENT[@]}" render "$OUT/files/snapshots.h5" --view axial --trim-ends 0.1 --out "$OUT/axial-view.png"
fi
echo "plots and files in $OUT/:"
ls "$OUT"
