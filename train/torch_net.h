#pragma once
// The CAM-Conv U-Net in libtorch, for training. It has no structure of its own: it runs the
// engine's Graph node by node with the ops' torch forms (train/torch_ops.h), and its parameters
// carry the model file's names, so an exported model is exactly what the engine loads.
#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "engine/graph.h"
#include "engine/model.h"
#include "train/torch_ops.h"

namespace camdepth::train {

class TorchNet {
 public:
  explicit TorchNet(const Model& m);  // copies the weights

  // rgb: uint8 [n, valid_h, valid_w, 3]; k: network intrinsics per sample. Returns every
  // tensor of the graph (built for the padded size h x w) by tensor id, concatenations whole.
  // skips, when given, also gets the encoder's skips (encoder_skip_nodes) by node name.
  std::vector<torch::Tensor> forward(const Graph& g, const torch::Tensor& rgb,
                                     const std::vector<Intrinsics>& k,
                                     std::map<std::string, torch::Tensor>* skips = nullptr);
  // The encoder alone, up to its last node: its skips by node name.
  std::map<std::string, torch::Tensor> encoder_skips(const Graph& g, const torch::Tensor& rgb,
                                                     const std::vector<Intrinsics>& k);
  // Batch-norms use batch statistics (and update the running ones) when training.
  void train(bool on) { training_ = on; }
  void freeze_batch_norm(bool on) { frozen_bn_ = on; }
  // The encoder's weights stop taking gradients and its batch norms keep their statistics, so
  // that what a pretrained encoder learnt from real photographs stays as it was. Call it before
  // trainable() is handed to an optimizer.
  void freeze_encoder();

  std::vector<torch::Tensor> trainable() const;
  const Architecture& arch() const { return model_.arch; }
  Model to_model() const { return to_model(params_); }  // current weights, for export
  Model to_model(const std::map<std::string, torch::Tensor>& weights) const;  // e.g. averaged
  std::map<std::string, torch::Tensor>& tensors() { return params_; }

 private:
  std::vector<torch::Tensor> run(const Graph& g, const torch::Tensor& rgb,
                                 const std::vector<Intrinsics>& k, bool encoder_only,
                                 std::map<std::string, torch::Tensor>* skips);

  Model model_;  // architecture and metadata; weights live in params_
  std::map<std::string, torch::Tensor> params_;
  bool training_ = false, frozen_bn_ = false, frozen_encoder_ = false;
};

torch::Tensor to_tensor(const StoredTensor& t);

// The encoder's nodes whose outputs the rest of the network reads: the skips the decoder and
// its CAM-Convs see. Empty for a network without an encoder.
std::vector<std::string> encoder_skip_nodes(const Graph& g);

}  // namespace camdepth::train
