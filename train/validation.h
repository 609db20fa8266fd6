#pragma once
// Validation during training: the checkpoint through the engine (as camdepth eval runs it) on
// held-out data sets, every so many steps, so that a run's log holds its curves on real
// cameras as well as its loss.
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "data/sample.h"

namespace camdepth::train {

struct ValidationSet {
  std::string name;
  std::shared_ptr<const data::Dataset> dataset;
};

struct ValidationOptions {
  double min_depth = 0.2, max_depth = 10;  // metres scored, as the real-camera table
  size_t limit = 0;                        // frames per set; 0: all
};

// {"NAME": {"abs_rel": …, "sc_inv": …, "d1": …, "images": …}, …} of the model file, metric
// depth against each set's ground truth.
nlohmann::json validate(const std::string& model_path, const std::vector<ValidationSet>& sets,
                        const ValidationOptions& o);

}  // namespace camdepth::train
