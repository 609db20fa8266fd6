#pragma once
// The network as data: everything the graph builder needs to know about a CAM-Conv U-Net.
// Parsed from the JSON stored in the model file's safetensors metadata.
#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace camdepth {

enum class Activation { kNone = 0, kRelu = 1, kLeakyRelu = 2, kElu = 3, kRelu6 = 4 };
enum class BlockType { kBasic, kBottleneck };
// resnet: torchvision's ResNet (stem, stages of blocks). mobilenet_v1: a 3x3 stride-2 stem
// convolution, then depthwise 3x3 + pointwise 1x1 pairs (MobileNetV1 and FastDepth's pruned
// encoder, with their names `encoder.0.conv`, `encoder.N.dw`, `encoder.N.pw`). mobilenet_v2:
// inverted residuals (1x1 expansion, depthwise 3x3, linear 1x1 projection, the block's input
// added where the shape allows) with TensorFlow's SAME padding, named as the ImageNet file
// (`encoder.features.N.expand|dw|project`, the stem `encoder.features.0.conv`, the last 1x1
// `encoder.features.<blocks + 1>.conv`).
enum class EncoderType { kResNet, kMobileNetV1, kMobileNetV2 };
// camconv_unet: the paper's U-Net (predictions on every level). fastdepth: FastDepth's
// NNConv5 decoder (5x5 depthwise + pointwise per level, nearest x2 upsampling, additive
// skips) ending in one metric depth map at the input resolution.
enum class Network { kCamConvUNet, kFastDepth };
enum class Head { kInverseDepth, kConfidence, kNormals };
// What the network reads of a pixel. luma: Rec. 601 Y' (cv::cvtColor's weights) in all three
// input channels, so that a network trained on renders cannot take their colours for distance.
enum class InputColour { kRgb, kLuma };
constexpr std::array<float, 3> kLumaWeights{0.299f, 0.587f, 0.114f};  // R, G, B
// Each image's values (0-1) moved to this mean and standard deviation before input_mean and
// input_std apply, so that exposure and global contrast carry no distance either.
struct InputStandardization {
  float mean = 0.f, std = 1.f;
};
// A flat image is stretched by at most 1 / this (one 8-bit step) rather than by its tiny spread.
constexpr float kMinStandardizedSpread = 1.f / 255.f;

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

struct DepthwiseBlockSpec {  // depthwise 3x3 (stride) + pointwise 1x1 (width)
  int width = 64;
  int stride = 1;
  int expansion = 1;  // mobilenet_v2: the 1x1 before widens by this (1: no expansion conv)
};

struct EncoderSpec {
  EncoderType type = EncoderType::kResNet;
  StemSpec stem;
  std::vector<DepthwiseBlockSpec> blocks;     // mobilenet_v1, mobilenet_v2
  Activation activation = Activation::kRelu;  // mobilenet: ReLU6 in FastDepth and MobileNetV2
  int head_channels = 0;                      // mobilenet_v2: the last 1x1 (1280); 0: none
  BlockType block = BlockType::kBasic;
  int expansion = 4;  // bottleneck only
  std::vector<StageSpec> stages;
  float bn_eps = 1e-5f;
};

inline bool is_mobilenet(const EncoderSpec& e) {
  return e.type == EncoderType::kMobileNetV1 || e.type == EncoderType::kMobileNetV2;
}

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

// Network::kFastDepth: decoder level i (1 = coarsest) is a 5x5 depthwise and a 1x1
// convolution of widths[i-1], then nearest x2; after the upsampling, the encoder's skip of that
// resolution is added where `additive_skip_levels` lists it (encoder levels, 1 = 1/2).
struct FastDepthDecoderSpec {
  std::vector<int> widths;
  int kernel = 5;
  std::vector<int> additive_skip_levels;
  Activation activation = Activation::kRelu;
};

struct Architecture {
  std::string name;
  Network network = Network::kCamConvUNet;
  std::array<float, 3> input_mean{0.485f, 0.456f, 0.406f};
  std::array<float, 3> input_std{0.229f, 0.224f, 0.225f};
  InputColour input_colour = InputColour::kRgb;
  std::optional<InputStandardization> input_standardization;  // none: values as they come
  int size_multiple = 32;
  int default_longest_side = 320;
  int default_width = 0, default_height = 0;  // > 0: the default working size is fixed
  EncoderSpec encoder;
  bool camconv = true;
  DecoderSpec decoder;
  FastDepthDecoderSpec fastdepth;            // Network::kFastDepth only
  std::vector<LevelPrediction> predictions;  // finest first, one per level
  std::optional<float> focal_normalization;  // f_n; none: the network predicts metric 1/m
  bool inverse_depth_softplus = false;       // otherwise linear

  // Prediction levels; a FastDepth network has one, at the input resolution (level 0).
  int levels() const { return static_cast<int>(predictions.size()); }
  static Architecture from_json(const nlohmann::json& j);  // validates, throws kInvalidModel
  nlohmann::json to_json() const;
};

const char* activation_name(Activation a);

}  // namespace camdepth
