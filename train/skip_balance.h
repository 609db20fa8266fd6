#pragma once
// Unit-scale skips for a pretrained MobileNetV2 encoder. ImageNet's MobileNetV2 hands the
// decoder linear projections with standard deviations of 4 to 6 (FastDepth's ReLU6 features:
// about 0.05), next to CAM-Conv maps of order 1. Adam's step moves a layer's output in proportion
// to its input's scale, so such skips make the decoder's effective learning rate tens of times
// the one asked for, and the training found only a near-constant map. The residual streams of
// MobileNetV2 are linear, so each stage that feeds a skip can be rescaled exactly: its
// projections (weights and biases) times s, the 1x1 expansions and the head that read it times
// 1/s. The encoder computes the same function; only the skips change scale.
#include <torch/torch.h>

#include <vector>

#include "engine/camera.h"
#include "engine/model.h"

namespace camdepth::train {

// Per skip level, finest first: the scale s its stream was multiplied by (1 for levels left
// alone: the head, and streams that are not skips).
struct SkipBalance {
  std::vector<double> scale;
  std::vector<double> std_before;
};

// Measures each skip stream's standard deviation on rgb (uint8 [n, h, w, 3], h and w multiples
// of the architecture's size multiple) and rescales the stream to `target`. MobileNetV2 encoders
// only; throws kInvalidArgument for others.
SkipBalance balance_skips(Model& m, const torch::Tensor& rgb, const std::vector<Intrinsics>& k,
                          double target = 1.0);

// The exact reparametrisation: stage_scale[i] multiplies the stream leaving block i (blocks of
// one residual stream must share a scale).
void rescale_streams(Model& m, const std::vector<double>& block_scale);

}  // namespace camdepth::train
