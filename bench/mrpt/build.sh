#!/usr/bin/env bash
# Builds bench/mrpt/carmen2rawlog.cpp against Debian's libmrpt-dev (MRPT 2.5.x).
# Usage: bench/mrpt/build.sh [BUILD_DIR]   (default bench/mrpt/build, gitignored)
# Needs: apt-get install -y mrpt-apps libmrpt-dev   (see README.md)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-${MRPT_BENCH_BUILD:-$here/build}}"
mkdir -p "$build"

mods="mrpt-obs mrpt-io mrpt-serialization mrpt-poses mrpt-math mrpt-system mrpt-core mrpt-rtti"
if pkg-config --exists $mods 2>/dev/null; then
  flags="$(pkg-config --cflags --libs $mods) -lz"
else
  # Debian's MRPT 2.5.8 ships CMake configs but no .pc files: each module keeps its headers
  # in /usr/include/mrpt/<module>/include, and its library is libmrpt-<module>.so.
  [ -d /usr/include/mrpt/obs/include ] || {
    echo "build.sh: MRPT headers not found: apt-get install -y mrpt-apps libmrpt-dev" >&2
    exit 1
  }
  flags=""
  for d in /usr/include/mrpt/*/include; do flags+=" -isystem $d"; done
  [ -d /usr/include/eigen3 ] && flags+=" -isystem /usr/include/eigen3"
  for m in $mods; do flags+=" -l$m"; done
  flags+=" -lz"
fi

# shellcheck disable=SC2086
g++ -std=c++17 -O2 -Wall -Wextra -o "$build/carmen2rawlog" "$here/carmen2rawlog.cpp" $flags
echo "built $build/carmen2rawlog"
