#pragma once
// The network as data: everything the graph builder needs to know about a CAM-Conv U-Net.
// Parsed from the JSON stored in the model file's safetensors metadata.
#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace camdepth {

enum class Activation { kNone = 0, kRelu = 1, kLeakyRelu = 2, kElu = 3 };
enum class BlockType { kBasic, kBottleneck };
enum class Head { kInverseDepth, kConfidence, kNormals };

struct StemSpec {
  int channels = 64;
  int kernel = 7;
  int stride = 2;
  bool max_pool = true;
};

struct StageSpec {
  int width = 64;  // bottleneck: inner width, output is width * expansion
  int depth = 1;
  int stride = 1;
};

struct EncoderSpec {
  StemSpec stem;
  BlockType block = BlockType::kBasic;
  int expansion = 4;  // bottleneck only
  std::vector<StageSpec> stages;
  float bn_eps = 1e-5f;
};

struct LevelPrediction {
  bool normals = false;  // inverse depth and confidence are always predicted
};

struct DecoderSpec {
  // One entry per level, finest (1/2) first; the last level is the bottleneck.
  std::vector<int> skip_widths;            // output of the (CAM-)conv on each skip connection
  std::vector<int> widths;                 // decoder feature width for levels 1..L-1 (finest first)
  int skip_kernel = 3;                     // kernel of the CAM-Conv / skip convolution
  int convs_per_level = 1;                 // 3x3 convolutions after each concatenation
  bool upsample_prediction_upconv = true;  // false: bilinear upsampling of the coarser prediction
  Activation activation = Activation::kRelu;
  float leaky_slope = 0.1f;
};

struct Architecture {
  std::string name;
  std::array<float, 3> input_mean{0.485f, 0.456f, 0.406f};
  std::array<float, 3> input_std{0.229f, 0.224f, 0.225f};
  int size_multiple = 32;
  int default_longest_side = 320;
  EncoderSpec encoder;
  bool camconv = true;
  DecoderSpec decoder;
  std::vector<LevelPrediction> predictions;  // finest first, one per level
  std::optional<float> focal_normalization;  // f_n; none: the network predicts metric 1/m
  bool inverse_depth_softplus = false;       // otherwise linear

  int levels() const { return static_cast<int>(predictions.size()); }
  static Architecture from_json(const nlohmann::json& j);  // validates, throws kInvalidModel
  nlohmann::json to_json() const;
};

const char* activation_name(Activation a);

}  // namespace camdepth
