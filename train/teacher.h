#pragma once
// A teacher encoder for feature distillation: a fixed copy of the network whose encoder holds
// other weights (FastDepth's, learnt from NYU's photographs), run on each training batch. The
// student's encoder skips are pulled towards the teacher's, so that what a pretrained encoder
// reads in real images is kept while the decoder learns from renders; --freeze-encoder is the
// limit of an infinite weight.
#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "engine/graph.h"
#include "engine/model.h"
#include "train/torch_net.h"

namespace camdepth::train {

class EncoderTeacher {
 public:
  // teacher: the student's architecture with the teacher's encoder weights.
  explicit EncoderTeacher(const Model& teacher);

  // The mean over the skips of the squared error relative to the teacher's mean square,
  // sum((s - t)^2) / sum(t^2): 0 where the student's encoder is the teacher's, 1 where it
  // answers zeros. student_skips: TorchNet::forward's skips on the same batch and graph.
  torch::Tensor loss(const Graph& g, const torch::Tensor& rgb, const std::vector<Intrinsics>& k,
                     const std::map<std::string, torch::Tensor>& student_skips);

 private:
  TorchNet net_;
};

}  // namespace camdepth::train
