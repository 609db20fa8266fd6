// One training step of camdepth-train (forward, the paper's losses, backward, Adam) on random
// data, without the data pipeline: what the network costs to train, apart from what rendering
// its data costs (camdepth_render_bench).
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include "bench/network_profile.h"
#include "engine/graph.h"
#include "engine/model.h"
#include "train/losses.h"
#include "train/torch_net.h"

namespace camdepth::bench {
namespace {

// Arg: the batch, at 256x192 (the shipped recipe's batch holds four such images' pixels).
void BM_TrainStep(benchmark::State& state) {
  torch::set_num_threads(2);
  torch::manual_seed(1);
  const int n = int(state.range(0)), h = 192, w = 256;
  const Model& m = *model_for("fastdepth-unet");  // random weights, seed 1
  train::TorchNet net(m);
  net.train(true);
  torch::optim::Adam opt(net.trainable(), torch::optim::AdamOptions(1e-4));
  const Graph g = build_graph(m.arch, n, h, w);
  const torch::Tensor rgb = torch::randint(0, 256, {n, h, w, 3}, torch::kUInt8);
  const torch::Tensor depth = torch::rand({n, 1, h, w}) * 4 + 0.5;
  const std::vector<Intrinsics> k(size_t(n), Intrinsics{221.7, 221.7, 128, 96});
  for (auto _ : state) {
    const auto outputs = net.forward(g, rgb, k);
    const train::LossTerms loss = train::compute_loss(g, outputs, depth, k, {});
    opt.zero_grad();
    loss.total.backward();
    opt.step();
  }
  state.counters["images/s"] =
      benchmark::Counter(double(n) * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TrainStep)->ArgName("batch")->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace camdepth::bench
