#pragma once
// The libtorch form of every op: the torch side of the op registry (engine/ops/op.h). Each form
// computes what the op's kernel and its C++ reference compute, differentiably, so that
// TorchNet trains exactly the network the engine runs; the bench's libtorch runner uses the same
// forms for the ops it does not specialise.
#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "engine/graph.h"

namespace camdepth::train {

struct TorchOpArgs {
  const Graph& graph;
  const Node& node;
  torch::Tensor input, residual;                       // undefined where the node has none
  const std::map<std::string, torch::Tensor>& params;  // by their model-file names
  const torch::Tensor& rgb;                            // uint8 [n, valid_h, valid_w, 3]
  const std::vector<Intrinsics>& k;
  const torch::Tensor& depth_scale;  // [n]: f_n / f, or ones
  // Batch norms normalise with the batch's statistics and update the running ones.
  bool batch_statistics = false;
};

using TorchForm = torch::Tensor (*)(const TorchOpArgs&);
// Throws kInvalidModel for a kind without a form.
TorchForm torch_form(OpKind kind);

torch::Tensor activate(const torch::Tensor& x, Activation a, float slope);
// Inverse depth, confidence and normals from a raw head output [n, 2|5, h, w], as the engine's
// heads kernel computes them. depth_scale: [n] (f_n / f, or ones).
torch::Tensor activate_heads(const torch::Tensor& raw, bool normals, bool softplus,
                             const torch::Tensor& depth_scale);
// ref::depth_heads: metric depth (for f_n) to [inverse depth, confidence, normals].
torch::Tensor depth_heads(const torch::Tensor& depth, const torch::Tensor& depth_scale,
                          const std::vector<Intrinsics>& k);
// ref::camconv_maps at h x w for a network input of full_w x full_h.
torch::Tensor camconv_maps(const std::vector<Intrinsics>& k, int full_w, int full_h, int h, int w);

}  // namespace camdepth::train
