#!/bin/sh
# Installs grancyl's Debian 12 (bookworm) packages with apt-get. Idempotent: when every
# package is already installed it does nothing (no apt-get update, works offline).
#
#   deploy/install-deps.sh              build + test dependencies, plus the optional ones
#   deploy/install-deps.sh --runtime    only the shared libraries the installed binaries need
#                                       (the second stage of deploy/Dockerfile)
# Options:
#   --no-optional   skip the optional packages (MDAnalysis and XDMF readers, clang-format)
#   --print         print the package list (one a line) and exit; installs nothing
#   --clean         remove /var/lib/apt/lists afterwards (container images)
#   --update        run apt-get update even when everything is installed
#   -h, --help      this text
# Runs as root, or through sudo when not root. Environment: APT_GET (default apt-get).
# Package lists are split into words on purpose (names never contain glob characters).
# shellcheck disable=SC2046,SC2086,SC2116,SC2005
set -eu

# Build: what the CMakeLists find_package / pkg_check_modules / find_program (libssl-dev:
# SHA-256 digests in server/; grpc++_reflection ships in libgrpc++-dev). Test: GTest/GMock,
# python3 with h5py and numpy (tests/io and the validation script scripts/test.sh runs, on
# /usr/bin/python3), python3-grpcio and python3-protobuf (a generic gRPC client in another
# language drives grancyld from reflection alone), openssl (the TLS tests make their
# certificates with it, and skip without it); git puts the commit into the build id stored in
# every HDF5 file.
# libeigen3-dev and libbenchmark-dev are part of the project's declared dependency set.
BUILD_PACKAGES="
cmake g++ make pkg-config
libeigen3-dev
libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
libhdf5-dev libspdlog-dev libssl-dev libsqlite3-dev libpng-dev
libcli11-dev libtomlplusplus-dev
libgtest-dev libgmock-dev libbenchmark-dev
python3 python3-h5py python3-numpy python3-grpcio python3-protobuf openssl git
"
# Nice to have: more HDF5 readers for tests/io (MDAnalysis, XDMF) and the style test
# (clang-format 14), each skipped when absent.
OPTIONAL_PACKAGES="
python3-mdanalysis python3-xdmf clang-format
"
# Runtime: grancyld, grancyl-client and grancyl link these (grancyl's own libraries are
# static). apt pulls in their dependencies (libgrpc29, libabsl, libfmt9, libcurl4, ...).
RUNTIME_PACKAGES="
libgrpc++1.51 libprotobuf32 libhdf5-103-1 libspdlog1.10 libsqlite3-0 libssl3
libpng16-16 libgomp1 libtomlplusplus3 libstdc++6 zlib1g
"

mode=build optional=1 print=0 clean=0 update=0
for arg in "$@"; do
  case "$arg" in
    --runtime) mode=runtime ;;
    --build) mode=build ;;
    --no-optional) optional=0 ;;
    --print) print=1 ;;
    --clean) clean=1 ;;
    --update) update=1 ;;
    -h|--help) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "install-deps.sh: unknown option $arg (try --help)" >&2; exit 2 ;;
  esac
done

if [ "$mode" = runtime ]; then
  required=$(echo $RUNTIME_PACKAGES) extra=""
else
  required=$(echo $BUILD_PACKAGES) extra=""
  [ "$optional" = 1 ] && extra=$(echo $OPTIONAL_PACKAGES)
fi

if [ "$print" = 1 ]; then
  for p in $required $extra; do echo "$p"; done
  exit 0
fi

say() { echo "install-deps: $*"; }
APT_GET=${APT_GET:-apt-get}
if [ "$(id -u)" = 0 ]; then
  as_root() { say "+ $*"; env DEBIAN_FRONTEND=noninteractive "$@"; }
elif command -v sudo >/dev/null 2>&1; then
  as_root() { say "+ sudo $*"; sudo env DEBIAN_FRONTEND=noninteractive "$@"; }
else
  echo "install-deps.sh: not root and no sudo; run it as root" >&2
  exit 1
fi

installed() {  # installed PKG: true when dpkg has it fully installed
  dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q ' installed$'
}
missing() {  # missing PKG...: the ones not installed
  for p in "$@"; do installed "$p" || echo "$p"; done
}
available() {  # available PKG: apt knows a version to install
  c=$(apt-cache policy "$1" 2>/dev/null | sed -n 's/^ *Candidate: *//p')
  [ -n "$c" ] && [ "$c" != "(none)" ]
}

need=$(echo $(missing $required))
want=$(echo $(missing $extra))
if [ -z "$need$want" ] && [ "$update" = 0 ]; then
  say "all $mode packages are installed ($(echo $required $extra | wc -w) packages); nothing to do"
  exit 0
fi
say "mode $mode; to install: ${need:-none}; optional: ${want:-none}"

as_root "$APT_GET" update
if [ -n "$need" ]; then
  as_root "$APT_GET" install -y --no-install-recommends $need
fi
if [ -n "$want" ]; then
  # Optional packages one at a time, so that one missing from the archive (python3-xdmf,
  # python3-mdanalysis on some architectures) does not stop the others or fail the script.
  for p in $want; do
    if ! available "$p"; then
      say "optional package $p is not available here; skipped"
    elif ! as_root "$APT_GET" install -y --no-install-recommends "$p"; then
      say "optional package $p did not install; skipped"
    fi
  done
fi
if [ "$clean" = 1 ]; then
  as_root "$APT_GET" clean
  as_root rm -rf /var/lib/apt/lists/*
fi

still=$(echo $(missing $required))
if [ -n "$still" ]; then
  echo "install-deps.sh: still missing: $still" >&2
  exit 1
fi
say "done: $mode packages installed"
