#!/usr/bin/env bash
# The main job on a fresh machine: install what is missing, build, and start camdepthd with
# the shipped model on 127.0.0.1:8080 (in the foreground; Ctrl-C or SIGTERM stops it).
# Extra arguments go to camdepthd, e.g. tools/run-main.sh --listen 0.0.0.0:8080
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
CAMDEPTH_WITH_TORCH=0 tools/install-deps.sh
tools/build.sh build -DCMAKE_BUILD_TYPE=Release -DCAMDEPTH_BUILD_TESTS=OFF -DCAMDEPTH_BUILD_BENCH=OFF \
  -DCAMDEPTH_BUILD_TRAINING=OFF
exec build/camdepthd --listen 127.0.0.1:8080 "$@"
