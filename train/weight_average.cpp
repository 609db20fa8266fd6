#include "train/weight_average.h"

#include <algorithm>

#include "engine/error.h"

namespace camdepth::train {

WeightAverage::WeightAverage(const std::map<std::string, torch::Tensor>& weights, double decay)
    : decay_(decay) {
  if (!(decay > 0 && decay < 1))
    fail(ErrorKind::kInvalidArgument, "the weight average's decay must be in (0, 1)");
  for (const auto& [name, t] : weights) average_[name] = t.detach().clone();
}

double WeightAverage::decay_at(int step) const {
  return std::min(decay_, (1.0 + step) / (10.0 + step));
}

void WeightAverage::update(const std::map<std::string, torch::Tensor>& weights, int step) {
  const double d = decay_at(step);
  torch::NoGradGuard no_grad;
  for (auto& [name, avg] : average_) avg.mul_(d).add_(weights.at(name).detach(), 1 - d);
}

void WeightAverage::assign(const std::map<std::string, torch::Tensor>& weights) {
  for (auto& [name, avg] : average_) {
    const auto it = weights.find(name);
    if (it == weights.end() || !it->second.sizes().equals(avg.sizes()))
      fail(ErrorKind::kInvalidModel,
           "the saved weight average does not match the network at " + name);
    avg = it->second.detach().clone().to(torch::kFloat32);
  }
}

}  // namespace camdepth::train
