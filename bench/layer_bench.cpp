// Single layers on the device: time and GFLOP/s of the convolution shapes the networks use.
#include <benchmark/benchmark.h>

#include <random>

#include "bench/bench_device.h"
#include "engine/ops/ops.h"

namespace camdepth::bench {
namespace {

DeviceTensor make(int n, int c, int h, int w, int halo) {
  DeviceTensor t;
  t.n = n;
  t.h = h;
  t.w = w;
  t.halo = halo;
  t.total = t.span = (c + 15) / 16;
  std::vector<float> host(t.floats(), 0.5f);
  t.buffer = cl::Buffer(device().context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR,
                        host.size() * 4, host.data());
  return t;
}

void BM_Conv(benchmark::State& state) {
  const int cin = int(state.range(0)), cout = int(state.range(1)), k = int(state.range(2));
  const int w = int(state.range(3)), h = int(state.range(4));
  const ConvAlgorithm algorithm =
      state.range(5) ? ConvAlgorithm::kWinograd : ConvAlgorithm::kDirect;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  ConvWeights cw;
  cw.weight.resize(size_t(cout) * cin * k * k);
  for (float& v : cw.weight) v = u(rng);
  cw.bias.assign(cout, 0.f);
  std::vector<int> map;
  for (int i = 0; i < (cin + 15) / 16 * 16; ++i) map.push_back(i < cin ? i : -1);
  const PackedConv p = pack_conv(device(), cw, cin, cout, k, 1, false, map, -1, algorithm);
  const DeviceTensor in = make(1, cin, h, w, k / 2), out = make(1, cout, h, w, 1);
  const ConvScratch scratch = make_conv_scratch(device(), conv_scratch_size(device(), p, out));
  auto run = [&] { enqueue_conv(device(), p, in, out, nullptr, Activation::kRelu, 0, &scratch); };
  run();  // compile for this shape
  device().queue().finish();
  for (auto _ : state) {
    for (int i = 0; i < 10; ++i) run();
    device().queue().finish();
  }
  // Winograd's GFLOP/s are "effective": the direct convolution's operations per second.
  const double flops = 2.0 * cin * cout * k * k * w * h * 10;
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops * state.iterations() / 1e9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Conv)
    ->ArgNames({"cin", "cout", "k", "w", "h", "winograd"})
    ->Args({32, 32, 3, 160, 120, 0})
    ->Args({32, 32, 3, 160, 120, 1})
    ->Args({48, 48, 3, 160, 120, 0})
    ->Args({48, 48, 3, 160, 120, 1})
    ->Args({64, 64, 3, 160, 120, 0})
    ->Args({64, 64, 3, 160, 120, 1})
    ->Args({64, 64, 3, 80, 60, 0})
    ->Args({64, 64, 3, 80, 60, 1})
    ->Args({96, 96, 3, 40, 30, 0})
    ->Args({96, 96, 3, 40, 30, 1})
    ->Args({128, 128, 3, 40, 30, 0})
    ->Args({128, 128, 3, 40, 30, 1})
    ->Args({128, 128, 3, 20, 15, 0})
    ->Args({128, 128, 3, 20, 15, 1})
    ->Args({256, 256, 3, 40, 30, 0})
    ->Args({256, 256, 3, 40, 30, 1})
    ->Args({64, 256, 1, 80, 60, 0})
    // The point-wise convolutions of the FastDepth-encoder U-Net at 320x256.
    ->Args({16, 56, 1, 160, 128, 0})
    ->Args({56, 88, 1, 80, 64, 0})
    ->Args({88, 120, 1, 80, 64, 0})
    ->Args({120, 144, 1, 40, 32, 0})
    ->Args({272, 288, 1, 20, 16, 0})
    ->Args({408, 376, 1, 20, 16, 0})
    // The shipped model's finest levels at 640x480, inputs whose last block is part-used
    // (38 = 32 + 6 maps, 66 = 32 + 32 + a 2-channel prediction, 69 = ... + 5).
    ->Args({38, 32, 3, 320, 240, 0})
    ->Args({66, 32, 3, 320, 240, 0})
    ->Args({66, 32, 3, 320, 240, 1})
    ->Args({69, 32, 3, 160, 120, 0})
    ->Args({69, 32, 3, 160, 120, 1})
    ->Args({54, 32, 3, 160, 120, 0})
    ->Args({54, 32, 3, 160, 120, 1})
    ->Args({70, 48, 3, 80, 60, 0})
    ->Args({70, 48, 3, 80, 60, 1})
    ->Args({101, 48, 3, 80, 60, 0})
    ->Args({101, 48, 3, 80, 60, 1})
    ->Args({133, 64, 3, 40, 30, 0})
    ->Args({133, 64, 3, 40, 30, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Depthwise convolutions move little arithmetic per byte: they are judged in GB/s, the bytes
// of one read of the input and one write of the output (the least any kernel must move),
// against BM_CopyBuffer's.
void BM_Depthwise(benchmark::State& state) {
  const int c = int(state.range(0)), k = int(state.range(1)), stride = int(state.range(2));
  const int w = int(state.range(3)), h = int(state.range(4));
  const int p = k / 2, ow = (w + 2 * p - k) / stride + 1, oh = (h + 2 * p - k) / stride + 1;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  ConvWeights cw;
  cw.weight.resize(size_t(c) * k * k);
  for (float& v : cw.weight) v = u(rng);
  cw.bias.assign(c, 0.f);
  std::vector<int> map;
  for (int i = 0; i < (c + 15) / 16 * 16; ++i) map.push_back(i < c ? i : -1);
  const PackedConv packed = pack_depthwise(device(), cw, c, k, stride, {p, p, p, p}, map);
  const DeviceTensor in = make(1, c, h, w, p), out = make(1, c, oh, ow, 1);
  auto run = [&] { enqueue_depthwise(device(), packed, in, out, Activation::kRelu6, 0); };
  run();
  device().queue().finish();
  for (auto _ : state) {
    for (int i = 0; i < 10; ++i) run();
    device().queue().finish();
  }
  const double bytes = 4.0 * 16 * in.total * (double(w) * h + double(ow) * oh) * 10;
  state.counters["GB/s"] =
      benchmark::Counter(bytes * state.iterations() / 1e9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Depthwise)
    ->ArgNames({"c", "k", "stride", "w", "h"})
    // FastDepth's encoder in the U-Net at 320x256, and its 5x5 decoder at 224x224.
    ->Args({16, 3, 1, 160, 128})
    ->Args({56, 3, 2, 160, 128})
    ->Args({120, 3, 1, 80, 64})
    ->Args({144, 3, 2, 80, 64})
    ->Args({256, 3, 1, 40, 32})
    ->Args({408, 3, 1, 20, 16})
    ->Args({56, 5, 1, 112, 112})
    ->Args({120, 5, 1, 56, 56})
    // Next to nothing to compute: the cost of a launch in a queue of launches.
    ->Args({16, 3, 1, 8, 8})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The device's copy of one buffer into another, 64 MiB each way: the bandwidth the memory
// gives this driver (bytes read plus bytes written).
void BM_CopyBuffer(benchmark::State& state) {
  const size_t bytes = size_t(64) << 20;
  cl::Buffer a(device().context(), CL_MEM_READ_WRITE, bytes),
      b(device().context(), CL_MEM_READ_WRITE, bytes);
  device().queue().enqueueFillBuffer(a, 1.f, 0, bytes);
  device().queue().enqueueCopyBuffer(a, b, 0, 0, bytes);
  device().queue().finish();
  for (auto _ : state) {
    device().queue().enqueueCopyBuffer(a, b, 0, 0, bytes);
    device().queue().finish();
  }
  state.counters["GB/s"] =
      benchmark::Counter(2.0 * bytes * state.iterations() / 1e9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CopyBuffer)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace camdepth::bench
