#!/usr/bin/env bash
# Every test on a fresh machine: install what is missing, check formatting, build with
# warnings as errors and run all tests (the Release tree is for /usr, so that deb_package
# packages it as it is); then the same under AddressSanitizer and UndefinedBehaviorSanitizer;
# then the fuzzers for a bounded time and the scheduler and daemon tests under
# ThreadSanitizer.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
# CI keeps the whole run well under 45 minutes: each phase says when it ended.
phase_done() { echo "run-tests: $1 done at $((SECONDS / 60)) min $((SECONDS % 60)) s"; }
# One PoCL cache for every tree: the kernels are the same source with the same options in each,
# so only the first tree's tests compile them (left unset, each tree's tests would compile them
# into their own kernel-cache folder, several minutes each).
export POCL_CACHE_DIR=${POCL_CACHE_DIR:-$root/build-pocl-cache}
mkdir -p "$POCL_CACHE_DIR"
tools/install-deps.sh
tools/check-format.sh
phase_done "set-up and format check"

# Every part switched on by name: tools/run-main.sh turns tests, benchmarks and training off in
# the same build tree, and CMake would remember that.
tools/build.sh build -DCMAKE_BUILD_TYPE=Release -DCAMDEPTH_WERROR=ON -DCAMDEPTH_SANITIZE=OFF \
  -DCAMDEPTH_BUILD_TESTS=ON -DCAMDEPTH_BUILD_BENCH=ON -DCAMDEPTH_BUILD_TRAINING=ON \
  -DCMAKE_INSTALL_PREFIX=/usr
(cd build && ctest -j"$(nproc)" --output-on-failure)
phase_done "Release build and tests"

# The training glue (libtorch) is left out here: what it runs is libtorch's, and its tests take
# a quarter of this suite; the data pipeline it feeds on is tested here through test_render
# and test_data. Clang compiles this tree in half the time GCC takes with the sanitizers on
# (and the Release tree stays GCC's, so both compilers' warnings are errors).
tools/build.sh build-asan -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCAMDEPTH_WERROR=ON \
  -DCAMDEPTH_SANITIZE=ON -DCAMDEPTH_BUILD_TESTS=ON -DCAMDEPTH_BUILD_BENCH=OFF \
  -DCAMDEPTH_BUILD_TRAINING=OFF
(source tools/asan-env.sh && cd build-asan && ctest -j"$(nproc)" --output-on-failure)
phase_done "sanitizer build and tests"

tools/fuzz.sh build-fuzz 10
phase_done "fuzzers"
tools/tsan.sh build-tsan
phase_done "ThreadSanitizer"
