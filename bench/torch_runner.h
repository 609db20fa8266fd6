#pragma once
// The network on libtorch, for the side-by-side comparison (camdepth_profile --compare).
//
// Two ways to run it, both with the same weights and the same graph as the engine:
// - eager: the trainer's TorchNet exactly as training runs it in evaluation mode (batch-norms
//   as ops, NCHW, the CAM-Conv maps computed per run);
// - tuned: libtorch's best honest chance at inference. Batch-norms are folded into the
//   convolutions, the CAM-Conv maps are computed once per camera, activations run in place,
//   and activations are kept in the layout oneDNN prefers: channels-last, or oneDNN's own
//   blocked format with the weights reordered once.
#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "engine/graph.h"
#include "engine/model.h"

namespace camdepth::bench {

enum class TorchLayout { kNchw, kChannelsLast, kBlocked };
std::string layout_name(TorchLayout layout);

class TorchRunner {
 public:
  virtual ~TorchRunner() = default;
  // rgb: uint8 [n, h, w, 3] at the graph's input size. Returns the finest level's activated
  // heads [n, 2, h/2, w/2] (inverse depth, confidence), dense NCHW.
  virtual torch::Tensor run(const torch::Tensor& rgb) = 0;
};

// k: network intrinsics per sample (the graph's batch).
std::unique_ptr<TorchRunner> make_eager_runner(const Graph& g, const Model& m,
                                               const std::vector<Intrinsics>& k);
std::unique_ptr<TorchRunner> make_tuned_runner(const Graph& g, const Model& m,
                                               const std::vector<Intrinsics>& k,
                                               TorchLayout layout);

}  // namespace camdepth::bench
