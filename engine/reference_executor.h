#pragma once
// Runs a graph with the plain C++ reference ops: the ground truth for whole-network tests.
#include <cstdint>
#include <map>
#include <vector>

#include "engine/graph.h"
#include "engine/model.h"
#include "engine/reference_ops.h"

namespace camdepth {

struct ReferenceOutputs {
  ref::Tensor depth;    // [inverse depth, confidence, ...] at the finest level
  ref::Tensor normals;  // heads output of the finest level with normals; normals at 2..4
};

// rgb: n images of valid_w x valid_h x 3 bytes; k: the network intrinsics of each image.
ReferenceOutputs run_reference(const Graph& g, const std::map<std::string, ConvWeights>& weights,
                               const std::vector<uint8_t>& rgb, int valid_w, int valid_h,
                               const std::vector<Intrinsics>& k,
                               std::vector<ref::Tensor>* all_tensors = nullptr);

}  // namespace camdepth
