#pragma once
// An exponential moving average of a network's weights and batch-norm statistics (Polyak
// averaging). Single snapshots of a run swing: the metric scale of the FastDepth-encoder
// U-Net moved by a factor of two between checkpoints 500 steps apart. The average is what a
// run validates and exports when it is on.
#include <torch/torch.h>

#include <map>
#include <string>

namespace camdepth::train {

class WeightAverage {
 public:
  // Starts as a copy of `weights`.
  WeightAverage(const std::map<std::string, torch::Tensor>& weights, double decay);

  // The decay at a step: min(decay, (1 + step) / (10 + step)), so that a fresh run's random
  // first weights fade quickly. It depends on the step alone: a resumed run averages alike.
  double decay_at(int step) const;
  void update(const std::map<std::string, torch::Tensor>& weights, int step);

  const std::map<std::string, torch::Tensor>& weights() const { return average_; }
  // Replaces the average (a resumed run's); names and shapes must match.
  void assign(const std::map<std::string, torch::Tensor>& weights);

 private:
  std::map<std::string, torch::Tensor> average_;
  double decay_;
};

}  // namespace camdepth::train
