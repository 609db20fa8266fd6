#!/usr/bin/env bash
# The scheduler, the connection table, the HTTP server and the daemon's Python tests (the Open
# Inference Protocol's included: one request there submits several images at once) under
# ThreadSanitizer, in their own tree with only what they need built. A reported race, lock
# inversion or thread leak ends the process with exit code 66, which fails the test.
# usage: tools/tsan.sh BUILD_DIR
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=$1
# Clang, as for the ASan tree: it compiles instrumented code in about half the time GCC takes.
cmake -S "$root" -B "$dir" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCAMDEPTH_WERROR=ON \
  -DCAMDEPTH_TSAN=ON -DCAMDEPTH_BUILD_TESTS=ON -DCAMDEPTH_BUILD_BENCH=OFF \
  -DCAMDEPTH_BUILD_TRAINING=OFF >/dev/null
cmake --build "$dir" -j"$(nproc)" --target test_scheduler test_connections test_http camdepthd \
  camdepth-client
# PoCL, LLVM and libstdc++ are not instrumented: PoCL's threads synchronise in code TSan does
# not see, so accesses made from those libraries (a string PoCL appends to on its own thread)
# are not checked. Our code, headers included, is.
export TSAN_OPTIONS="halt_on_error=1 exitcode=66 second_deadlock_stack=1 \
ignore_noninstrumented_modules=1 suppressions=$root/tools/tsan.supp"
cd "$dir"
ctest --output-on-failure -j"$(nproc)" \
  -R '^(Scheduler\.|ConnectionTable\.|HttpServer\.|server_daemon$|server_connections$|server_faults$|server_open_inference$)'
