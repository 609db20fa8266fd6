#!/usr/bin/env bash
# Every test on a fresh machine: install what is missing, check formatting, build with
# warnings as errors and run all tests (the Release tree is for /usr, so that deb_package
# packages it as it is); then the same under AddressSanitizer and UndefinedBehaviorSanitizer;
# then the fuzzers for a bounded time and the scheduler and daemon tests under
# ThreadSanitizer.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
tools/install-deps.sh
tools/check-format.sh

# Every part switched on by name: tools/run-main.sh turns tests, benchmarks and training off in
# the same build tree, and CMake would remember that.
tools/build.sh build -DCMAKE_BUILD_TYPE=Release -DCAMDEPTH_WERROR=ON -DCAMDEPTH_SANITIZE=OFF \
  -DCAMDEPTH_BUILD_TESTS=ON -DCAMDEPTH_BUILD_BENCH=ON -DCAMDEPTH_BUILD_TRAINING=ON \
  -DCMAKE_INSTALL_PREFIX=/usr
(cd build && ctest -j"$(nproc)" --output-on-failure)

# The training glue (libtorch) is left out here: what it runs is libtorch's, and its tests take
# a quarter of this suite; the data pipeline it feeds on is tested here through test_render
# and test_data.
tools/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAMDEPTH_WERROR=ON \
  -DCAMDEPTH_SANITIZE=ON -DCAMDEPTH_BUILD_TESTS=ON -DCAMDEPTH_BUILD_BENCH=OFF \
  -DCAMDEPTH_BUILD_TRAINING=OFF
(cd build-asan && LSAN_OPTIONS="suppressions=$root/tools/lsan.supp" ctest -j"$(nproc)" --output-on-failure)

# fuzz_camera_info is left out: OpenCV 4.6's YAML parser loops for ever on some plain-ASCII
# inputs (tests/fuzz/opencv-hangs/), which no check of ours can rule out; run it by hand.
tools/fuzz.sh build-fuzz 10 architecture config http_request image_decode predict_json safetensors
tools/tsan.sh build-tsan
