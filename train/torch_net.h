#pragma once
// The CAM-Conv U-Net in libtorch, for training. It has no structure of its own: it runs the
// engine's Graph node by node with torch ops, and its parameters carry the model file's names,
// so an exported model is exactly what the engine loads.
#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "engine/graph.h"
#include "engine/model.h"

namespace camdepth::train {

class TorchNet {
 public:
  explicit TorchNet(const Model& m);  // copies the weights

  // rgb: uint8 [n, valid_h, valid_w, 3]; k: network intrinsics per sample. Returns every
  // tensor of the graph (built for the padded size h x w) by tensor id, concatenations whole.
  std::vector<torch::Tensor> forward(const Graph& g, const torch::Tensor& rgb,
                                     const std::vector<Intrinsics>& k);
  // Batch-norms use batch statistics (and update the running ones) when training.
  void train(bool on) { training_ = on; }
  void freeze_batch_norm(bool on) { frozen_bn_ = on; }

  std::vector<torch::Tensor> trainable() const;
  const Architecture& arch() const { return model_.arch; }
  Model to_model() const;  // current weights, for export
  std::map<std::string, torch::Tensor>& tensors() { return params_; }

 private:
  torch::Tensor conv(const Node& nd, const torch::Tensor& x);
  Model model_;  // architecture and metadata; weights live in params_
  std::map<std::string, torch::Tensor> params_;
  bool training_ = false, frozen_bn_ = false;
};

// Inverse depth, confidence and normals from a raw head output [n, 2|5, h, w], as the engine's
// heads kernel computes them. depth_scale: [n] (f_n / f, or ones).
// ref::depth_heads: metric depth (for f_n) to [inverse depth, confidence, normals].
torch::Tensor depth_heads(const torch::Tensor& depth, const torch::Tensor& depth_scale,
                          const std::vector<Intrinsics>& k);
torch::Tensor activate_heads(const torch::Tensor& raw, bool normals, bool softplus,
                             const torch::Tensor& depth_scale);

torch::Tensor to_tensor(const StoredTensor& t);

}  // namespace camdepth::train
