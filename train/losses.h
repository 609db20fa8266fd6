#pragma once
// The paper's training losses (BRIEF.md §1), over every prediction level. Each term is a mean
// over the valid pixels of its level, so weights mean the same at every resolution.
#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "engine/graph.h"

namespace camdepth::train {

// The depth term: the paper's L1 on inverse depth weighs a relative error at 0.5 m 6 times one
// at 3 m (d xi = xi d log xi), so close views decide the scale of everything that looks like
// them; L1 on log inverse depth is the relative error at every distance (what abs.rel scores).
enum class DepthLoss { kInverse, kLog };

struct LossWeights {
  double depth = 150, gradient = 100, confidence = 50, normals = 25;  // the paper's values
  DepthLoss depth_loss = DepthLoss::kInverse;
  double level_decay = 0.6;     // level i (1/2^i resolution) is weighted decay^i
  double confidence_scale = 1;  // target exp(-scale * |xi - xi_gt|); the authors' code used 10
};

struct LossTerms {
  torch::Tensor total;
  double depth = 0, gradient = 0, confidence = 0, normals = 0;
};

// outputs: TorchNet::forward of graph g; depth: [n, 1, g.h, g.w] metric z-depth of the
// padded network input (0 invalid); k: network intrinsics per sample.
LossTerms compute_loss(const Graph& g, const std::vector<torch::Tensor>& outputs,
                       const torch::Tensor& depth, const std::vector<Intrinsics>& k,
                       const LossWeights& w);

// Camera-frame unit normals [n, 3, h, w] (facing the camera) from z-depth [n, 1, h, w] of a
// level whose pixels are `stride` network pixels wide, and their validity mask [n, 1, h, w].
std::pair<torch::Tensor, torch::Tensor> normals_from_depth(const torch::Tensor& depth,
                                                           const std::vector<Intrinsics>& k,
                                                           int stride);

// The scale-invariant gradient field g_h of inverse depth [n, 1, h, w] at spacing h, on the
// (h - spacing) x (w - spacing) region: [n, 2, h', w'].
torch::Tensor scale_invariant_gradient(const torch::Tensor& xi, int spacing);

}  // namespace camdepth::train
