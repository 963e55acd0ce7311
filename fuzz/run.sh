#!/usr/bin/env bash
# Runs each libFuzzer target for SECONDS on a working copy of its seed corpus
# (tests/fuzz/corpus/<kind>), one after the other, and prints libFuzzer's final stats.
#   fuzz/run.sh BUILD_DIR [SECONDS] [TARGET...]
# Crashes, timeouts and OOMs are written to BUILD_DIR/fuzz-out/<target>/ (crash-*, timeout-*,
# oom-*); copy a reproducer to tests/fuzz/corpus/<kind>/found-<what>... once it is fixed, or to
# tests/fuzz/corpus/open-issues/<kind>/ while it is not (see docs/reliability.md).
set -euo pipefail
case "${1:-}" in -h|--help) sed -n "2,7p" "$0" | sed "s/^# \{0,1\}//"; exit 0 ;; esac
build=${1:?usage: fuzz/run.sh BUILD_DIR [SECONDS] [TARGET...]}
seconds=${2:-60}
shift $(( $# > 1 ? 2 : 1 ))
root=$(cd "$(dirname "$0")/.." && pwd)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_scene_file fuzz_checkpoint fuzz_h5md fuzz_timeseries fuzz_submit_request)

kind_of() {
  case $1 in
    fuzz_scene_file) echo scene ;; fuzz_checkpoint) echo checkpoint ;; fuzz_h5md) echo h5md ;;
    fuzz_timeseries) echo timeseries ;; fuzz_submit_request) echo request ;;
  esac
}

find_bin() { find "$build" -type f -name "$1" -perm -u+x | head -1; }

for t in "${targets[@]}"; do
  bin=$(find_bin "$t")
  [ -n "$bin" ] || { echo "$t: not built in $build" >&2; continue; }
  kind=$(kind_of "$t")
  work="$build/fuzz-corpus/$t"
  out="$build/fuzz-out/$t"
  mkdir -p "$work" "$out"
  if [ "$kind" = request ]; then
    # SubmitRunRequest messages: the request corpus, and every scene file as scene_toml.
    python3 - "$root" "$work" <<'PY'
import pathlib, subprocess, sys
root, work = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
proto = root / "proto"
def encode(text, name):
    r = subprocess.run(["protoc", "--encode=grancyl.v1.SubmitRunRequest", "-I", str(proto),
                        "grancyl/v1/grancyl.proto"], input=text.encode(), capture_output=True)
    if r.returncode == 0:
        (work / name).write_bytes(r.stdout)
for f in sorted((root / "tests/fuzz/corpus/request").glob("*.textproto")):
    encode(f.read_text(), "seed-" + f.stem)
for f in sorted((root / "tests/fuzz/corpus/scene").glob("*.toml")):
    body = f.read_bytes()
    esc = "".join("\\%03o" % b if b < 32 or b > 126 or b in (34, 92) else chr(b) for b in body)
    encode('scene_toml: "' + esc + '"', "seed-scene-" + f.stem)
PY
  else
    cp -n "$root/tests/fuzz/corpus/$kind"/* "$work"/ 2>/dev/null || true
  fi
  extra=()
  # FUZZ_KEEP_GOING=1: fork mode past crashes, OOMs and timeouts, to collect more than the first.
  [ "${FUZZ_KEEP_GOING:-0}" = 1 ] && extra=(-fork=1 -ignore_timeouts=1 -ignore_crashes=1 -ignore_ooms=1)
  echo "== $t: $seconds s on $(ls "$work" | wc -l) seed inputs"
  set +e
  ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1 "$bin" "$work" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 \
    -max_len=131072 -print_final_stats=1 -artifact_prefix="$out/" "${extra[@]}" >"$out/log.txt" 2>&1
  rc=$?
  set -e
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb|stat::new_units_added|#[0-9]+.*DONE|SUMMARY|ERROR: libFuzzer|==ERROR|Test unit written|fuzz target exited|INFO: fuzzed for|crashes:|timeouts:" "$out/log.txt" | tail -8
  echo "   exit $rc; artifacts: $(ls "$out" | grep -v log.txt | tr '\n' ' ')"
done
