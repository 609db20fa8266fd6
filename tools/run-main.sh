#!/usr/bin/env bash
# The main job on a fresh machine: install what is missing, build, and run `camdepth predict`
# on the sample image with the shipped model. Outputs go to out/sample/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
CAMDEPTH_WITH_TORCH=0 tools/install-deps.sh
tools/build.sh build -DCMAKE_BUILD_TYPE=Release -DCAMDEPTH_BUILD_TESTS=OFF -DCAMDEPTH_BUILD_BENCH=OFF \
  -DCAMDEPTH_BUILD_TRAINING=OFF
# The sample image was rendered with f = 500 px and the principal point at the centre.
build/camdepth predict tools/data/sample.png --f 500 --cx 320 --cy 240 --out out/sample "$@"
