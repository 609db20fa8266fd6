#include <benchmark/benchmark.h>

#include <cstdlib>
#include <iostream>

#include "bench/bench_device.h"

namespace camdepth::bench {
Device& device() {
  static std::unique_ptr<Device> d = [] {
    const char* sel = std::getenv("CAMDEPTH_BENCH_DEVICE");
    auto dev = Device::open(sel ? sel : "", "");
    std::cerr << "device: " << dev->info().name << " (" << dev->params().row << " row)\n";
    return dev;
  }();
  return *d;
}
}  // namespace camdepth::bench

BENCHMARK_MAIN();
