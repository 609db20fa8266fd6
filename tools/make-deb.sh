#!/usr/bin/env bash
# Builds the Debian package: a Release tree installed under /usr (so that the unit, the config
# in /etc/camdepth and the model path agree), then CPack. usage: tools/make-deb.sh [BUILD_DIR]
# Prints the path of the .deb.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=${1:-$root/build-deb}
tools_build=("$root/tools/build.sh" "$dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr
  -DCAMDEPTH_BUILD_TESTS=OFF -DCAMDEPTH_BUILD_BENCH=OFF -DCAMDEPTH_BUILD_TRAINING=OFF)
"${tools_build[@]}" >&2
(cd "$dir" && cpack -G DEB >&2)
ls "$dir"/camdepth_*.deb
