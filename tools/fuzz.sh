#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz; clang with ASan and UBSan) in BUILD_DIR and runs
# each for SECONDS from its seed corpus: the committed seeds and crash regressions in
# tests/fuzz/corpus/<name>/ and the generated ones (make_seeds). A crash, a sanitizer report,
# a leak, an input slower than 10 s or over 2 GiB fails the run; the input is kept in
# BUILD_DIR/artifacts/. Prints one line per target: executions, coverage, corpus size.
# usage: tools/fuzz.sh BUILD_DIR SECONDS [NAME...]   (NAME: http_request, config, ...)
# CAMDEPTH_FUZZ_SEED: libFuzzer's -seed; 1 by default, so that CI explores the same inputs
# every run; 0 for a new exploration each time (longer runs by hand).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=$1
seconds=$2
shift 2
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(architecture camera_info config http_request image_decode
  infer_request predict_json safetensors)

cmake -S "$root" -B "$dir" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCAMDEPTH_WERROR=ON -DCAMDEPTH_FUZZ=ON -DCAMDEPTH_BUILD_TESTS=OFF -DCAMDEPTH_BUILD_BENCH=OFF \
  -DCAMDEPTH_BUILD_TRAINING=OFF >/dev/null
cmake --build "$dir" --target fuzzers -j"$(nproc)"

generated=$dir/seeds
rm -rf "$generated"
"$dir/tests/fuzz/make_seeds" "$generated" "$root"
mkdir -p "$dir/artifacts" "$dir/logs"
# Leaks are checked after every input; OpenCV's and PoCL's one-time allocations are not ours.
export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1
source "$root/tools/asan-env.sh"
export TMPDIR=${TMPDIR:-/tmp}
failed=()
for name in "${names[@]}"; do
  # What this run finds; each run starts from the seeds alone, so that runs are repeatable.
  corpus=$dir/corpus/$name
  rm -rf "$corpus"
  mkdir -p "$corpus"
  seeds=()
  for d in "$root/tests/fuzz/corpus/$name" "$generated/$name"; do
    [ -d "$d" ] && seeds+=("$d")
  done
  [ "$name" = architecture ] && seeds+=("$root/models/arch")
  log=$dir/logs/$name.log
  if "$dir/tests/fuzz/fuzz_$name" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -seed="${CAMDEPTH_FUZZ_SEED:-1}" -print_final_stats=1 -artifact_prefix="$dir/artifacts/$name-" \
    "$corpus" "${seeds[@]}" >"$log" 2>&1; then
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
    echo "fuzz_$name: ${runs:-?} inputs in ${seconds} s, $cov, corpus $(ls "$corpus" | wc -l) new"
  else
    echo "fuzz_$name FAILED; the end of $log:"
    tail -40 "$log"
    failed+=("$name")
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzzers that failed: ${failed[*]} (inputs in $dir/artifacts/; add each as a regression" \
    "seed in tests/fuzz/corpus/<name>/ once fixed)"
  exit 1
fi
