#!/usr/bin/env bash
# Every test on a fresh machine: install what is missing, check formatting, build with
# warnings as errors and run all tests, then the same under AddressSanitizer and
# UndefinedBehaviorSanitizer.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
tools/install-deps.sh
tools/check-format.sh

# Every part switched on by name: tools/run-main.sh turns tests, benchmarks and training off in
# the same build tree, and CMake would remember that.
tools/build.sh build -DCMAKE_BUILD_TYPE=Release -DCAMDEPTH_WERROR=ON -DCAMDEPTH_SANITIZE=OFF \
  -DCAMDEPTH_BUILD_TESTS=ON -DCAMDEPTH_BUILD_BENCH=ON -DCAMDEPTH_BUILD_TRAINING=ON
(cd build && ctest -j"$(nproc)" --output-on-failure)

tools/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAMDEPTH_WERROR=ON \
  -DCAMDEPTH_SANITIZE=ON -DCAMDEPTH_BUILD_TESTS=ON -DCAMDEPTH_BUILD_BENCH=OFF \
  -DCAMDEPTH_BUILD_TRAINING=ON
(cd build-asan && LSAN_OPTIONS="suppressions=$root/tools/lsan.supp" ctest -j"$(nproc)" --output-on-failure)
