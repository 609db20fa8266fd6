#pragma once
// The pieces of camdepth_profile: timing whole networks on the engine and on libtorch, timing
// the engine layer by layer, and the Markdown tables of the results.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "bench/torch_runner.h"
#include "engine/device.h"
#include "engine/graph.h"
#include "engine/model.h"

namespace camdepth::bench {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t);

struct Config {
  std::string arch;  // models/arch/<arch>.json; "small" runs the shipped model's weights
  int n = 1, w = 0, h = 0;
};

struct Peak {
  double all = 0, one = 0;  // GFLOP/s on every core, on one
  int threads = 1;
};

struct TorchTiming {
  double seconds = 0;
  double max_difference = 0;  // max |torch - engine| / max |engine| over the finest heads
};

struct NetworkRun {
  Config config;
  std::shared_ptr<const Model> model;
  Graph graph;
  std::vector<Intrinsics> k;
  std::vector<uint8_t> rgb;  // [n][h][w][3]
  double engine_seconds = 0, device_mib = 0;
  std::vector<float> engine_output;  // finest heads, inverse depth and confidence, NCHW
  TorchTiming torch_eager, torch_tuned;
  std::string tuned_layout;
};

// The shipped model ("shipped") or an architecture of models/arch with random weights, loaded
// once per process.
std::shared_ptr<const Model> model_for(const std::string& net);
// The graph, weights, intrinsics and input of a configuration, not yet timed.
NetworkRun describe(const Config& c);
NetworkRun time_engine(Device& d, const Config& c, int repeats);
TorchTiming time_runner(TorchRunner& runner, const NetworkRun& r, int repeats);

std::string whole_network_table(const std::vector<NetworkRun>& runs, const Peak& peak,
                                bool with_torch);
std::string per_layer_table(Device& d, int repeats, const Config& c, const Peak& peak);
// Throws if libtorch's output differs from the engine's by more than float rounding allows.
void check_agreement(const std::vector<NetworkRun>& runs);
// Replaces the text between <!-- profile:begin --> and <!-- profile:end --> in file.
void replace_section(const std::string& file, const std::string& text);

}  // namespace camdepth::bench
