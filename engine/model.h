#pragma once
// A model: its architecture and its weights, checked against each other. Batch-norms are
// folded into the preceding convolutions here, once, so executors only see conv + bias.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "engine/architecture.h"
#include "engine/graph.h"
#include "engine/safetensors.h"

namespace camdepth {

struct ConvWeights {
  std::vector<float> weight;  // conv: [cout][cin][k][k]; deconv: [cin][cout][4][4]
  std::vector<float> bias;    // [cout]
};

struct Model {
  std::string path;
  std::string id;       // metadata "id", else the architecture name
  std::string version;  // metadata "version"
  Architecture arch;
  std::map<std::string, StoredTensor> tensors;

  static Model load(const std::string& path);  // validates; throws kInvalidModel naming the tensor
  // load() of a file already read: its architecture from the metadata, its weights checked.
  static Model from_file(SafetensorsFile file, const std::string& path);
  // Weights named as the architecture names them, checked as load() checks a file's (every
  // tensor present with its shape, none unused); path names them in errors.
  static Model with_weights(const Architecture& arch, std::map<std::string, StoredTensor> tensors,
                            const std::string& path);
  static Model random(const Architecture& arch, uint64_t seed);
  void save(const std::string& path, bool as_f16 = false) const;
  int64_t parameter_count() const;
  // Conv name -> folded weights, for every conv and deconv of the graph.
  std::map<std::string, ConvWeights> folded() const;
};

// The encoder's tensors are the ones named `encoder.*`; the rest (decoder, CAM-Convs, heads)
// is `decoder.*`.
inline bool is_encoder_tensor(const std::string& name) { return name.rfind("encoder.", 0) == 0; }

// Copies a pretrained encoder (safetensors) into m's `encoder.*` tensors: a classifier's
// (torchvision ResNet, MobileNetV2: names without a prefix; fc.*, classifier.* and
// num_batches_tracked ignored) or a depth network's (`encoder.*`; its decoder.* ignored). Any
// other tensor, a wrong shape or a missing encoder tensor is an error naming it.
void load_encoder(Model& m, const std::string& path);

// The model camdepth ships: $CAMDEPTH_MODEL if set; else, for an installed binary,
// <prefix>/share/camdepth/models/<shipped>.safetensors beside its bin/; else the source
// tree's models/<shipped>.safetensors (CAMDEPTH_SHIPPED_MODEL_ID in CMakeLists.txt).
std::string shipped_model_path();

}  // namespace camdepth
