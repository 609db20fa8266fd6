#include "engine/architecture.h"

#include <array>
#include <cfloat>
#include <climits>
#include <cmath>
#include <type_traits>

#include "engine/error.h"

namespace camdepth {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& what) {
  fail(ErrorKind::kInvalidModel, "architecture: " + what);
}

template <typename T>
struct IsArray : std::false_type {};
template <typename E, size_t N>
struct IsArray<std::array<E, N>> : std::true_type {};

// nlohmann converts any number to any arithmetic type, and a number past an int's or a float's
// range is undefined behaviour (found by fuzz_architecture), so numbers are checked here.
int int_of(const json& v, const std::string& key) {
  if (!v.is_number_integer()) bad("'" + key + "' must be an integer");
  const bool too_large = v.is_number_unsigned()
                             ? v.get<uint64_t>() > uint64_t{INT_MAX}
                             : v.get<int64_t>() > INT_MAX || v.get<int64_t>() < INT_MIN;
  if (too_large) bad("'" + key + "' is out of range");
  return static_cast<int>(v.get<int64_t>());
}

float float_of(const json& v, const std::string& key) {
  if (!v.is_number()) bad("'" + key + "' must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d) || std::fabs(d) > FLT_MAX) bad("'" + key + "' is out of range");
  return static_cast<float>(d);
}

template <typename T>
T convert(const json& v, const std::string& key) {
  if constexpr (std::is_same_v<T, int>) {
    return int_of(v, key);
  } else if constexpr (std::is_same_v<T, float>) {
    return float_of(v, key);
  } else if constexpr (IsArray<T>::value) {
    T out{};
    if (!v.is_array() || v.size() != out.size())
      bad("'" + key + "' needs " + std::to_string(out.size()) + " entries");
    for (size_t i = 0; i < out.size(); ++i) out[i] = convert<typename T::value_type>(v[i], key);
    return out;
  } else {
    try {
      return v.get<T>();
    } catch (const json::exception&) {
      bad("key '" + key + "' has the wrong type");
    }
  }
}

template <typename T>
T value_or(const json& j, const char* key, T fallback) {
  if (!j.contains(key)) return fallback;
  return convert<T>(j.at(key), key);
}

int positive(const json& j, const char* key, int fallback) {
  const int v = value_or<int>(j, key, fallback);
  if (v <= 0) bad(std::string("'") + key + "' must be > 0, got " + std::to_string(v));
  return v;
}

Activation parse_activation(const std::string& s) {
  if (s == "none") return Activation::kNone;
  if (s == "relu") return Activation::kRelu;
  if (s == "leaky_relu") return Activation::kLeakyRelu;
  if (s == "elu") return Activation::kElu;
  if (s == "relu6") return Activation::kRelu6;
  bad("unknown activation '" + s + "' (none, relu, leaky_relu, elu, relu6)");
}

std::vector<int> int_list(const json& j, const char* key, size_t expected) {
  if (!j.contains(key) || !j.at(key).is_array()) bad(std::string("'") + key + "' must be a list");
  std::vector<int> out;
  for (const auto& v : j.at(key)) {
    out.push_back(int_of(v, key));
    if (out.back() <= 0) bad(std::string("'") + key + "' must hold positive integers");
  }
  if (out.size() != expected)
    bad(std::string("'") + key + "' needs " + std::to_string(expected) + " entries");
  return out;
}

EncoderSpec parse_mobilenet(const json& j, EncoderType type) {
  EncoderSpec e;
  e.type = type;
  const json stem = j.value("stem", json::object());
  e.stem.channels = positive(stem, "channels", 32);
  e.stem.kernel = 3;
  e.stem.max_pool = false;
  e.activation = parse_activation(value_or<std::string>(j, "activation", "relu6"));
  if (!j.contains("blocks") || !j.at("blocks").is_array() || j.at("blocks").empty())
    bad("'encoder.blocks' must be a non-empty list");
  for (const auto& b : j.at("blocks")) {
    DepthwiseBlockSpec spec;
    spec.width = positive(b, "width", 64);
    spec.stride = positive(b, "stride", 1);
    if (spec.stride > 2) bad("block strides must be 1 or 2");
    if (type == EncoderType::kMobileNetV2) spec.expansion = positive(b, "expansion", 6);
    e.blocks.push_back(spec);
  }
  if (type == EncoderType::kMobileNetV2 && j.contains("head_channels"))
    e.head_channels = positive(j, "head_channels", 0);
  return e;
}

EncoderSpec parse_encoder(const json& j) {
  if (!j.is_object()) bad("'encoder' must be an object");
  const std::string type = value_or<std::string>(j, "type", "resnet");
  if (type == "mobilenet_v1") return parse_mobilenet(j, EncoderType::kMobileNetV1);
  if (type == "mobilenet_v2") return parse_mobilenet(j, EncoderType::kMobileNetV2);
  if (type != "resnet")
    bad("unknown encoder type '" + type + "' (resnet, mobilenet_v1, mobilenet_v2)");
  EncoderSpec e;
  const json stem = j.value("stem", json::object());
  e.stem.channels = positive(stem, "channels", 64);
  e.stem.kernel = positive(stem, "kernel", 7);
  e.stem.stride = positive(stem, "stride", 2);
  e.stem.max_pool = value_or<bool>(stem, "max_pool", true);
  if (e.stem.stride != 2) bad("the stem stride must be 2");
  if (e.stem.kernel % 2 == 0) bad("the stem kernel must be odd");
  const std::string block = value_or<std::string>(j, "block", "basic");
  if (block == "basic") {
    e.block = BlockType::kBasic;
  } else if (block == "bottleneck") {
    e.block = BlockType::kBottleneck;
  } else {
    bad("unknown block '" + block + "' (basic, bottleneck)");
  }
  e.expansion = positive(j, "expansion", 4);
  e.bn_eps = value_or<float>(j, "bn_eps", 1e-5f);
  if (!(e.bn_eps > 0)) bad("'bn_eps' must be > 0");
  if (!j.contains("stages") || !j.at("stages").is_array() || j.at("stages").empty())
    bad("'encoder.stages' must be a non-empty list");
  for (const auto& s : j.at("stages")) {
    StageSpec st;
    st.width = positive(s, "width", 64);
    st.depth = positive(s, "depth", 1);
    st.stride = positive(s, "stride", 1);
    if (st.stride > 2) bad("stage strides must be 1 or 2");
    e.stages.push_back(st);
  }
  return e;
}

// Levels: level k has resolution 1/2^k. The stem gives level 1, the max-pool level 2, and
// each stride-2 stage one more. Every level needs a feature map to serve as its skip.
int count_levels(const EncoderSpec& e) {
  if (is_mobilenet(e)) {
    int level = 1;
    for (const auto& b : e.blocks) level += b.stride == 2;
    return level;
  }
  int level = 1;
  bool level_has_stage_output = true;  // the stem output is level 1's skip
  if (e.stem.max_pool) {
    level = 2;
    level_has_stage_output = false;
  }
  for (const auto& s : e.stages) {
    if (s.stride == 2) {
      if (!level_has_stage_output) bad("level " + std::to_string(level) + " has no stage output");
      ++level;
    }
    level_has_stage_output = true;
  }
  if (!level_has_stage_output) bad("the last level has no stage output");
  return level;
}

// Channels of the encoder's skip feature on each level, finest (1/2) first.
std::vector<int> skip_channels(const EncoderSpec& e) {
  std::vector<int> out{e.stem.channels};
  if (is_mobilenet(e)) {
    for (const auto& b : e.blocks) {
      if (b.stride == 2) out.push_back(0);
      out.back() = b.width;
    }
    if (e.head_channels > 0) out.back() = e.head_channels;
    return out;
  }
  const int expansion = e.block == BlockType::kBottleneck ? e.expansion : 1;
  if (e.stem.max_pool) out.push_back(0);
  for (const auto& s : e.stages) {
    if (s.stride == 2) out.push_back(0);
    out.back() = s.width * expansion;
  }
  return out;
}

FastDepthDecoderSpec parse_fastdepth_decoder(const json& d, const EncoderSpec& e, int levels) {
  FastDepthDecoderSpec f;
  f.widths = int_list(d, "widths", levels);
  f.kernel = positive(d, "kernel", 5);
  if (f.kernel % 2 == 0) bad("the decoder kernel must be odd");
  f.activation = parse_activation(value_or<std::string>(d, "activation", "relu"));
  const std::vector<int> skips = skip_channels(e);
  for (const auto& v : d.value("additive_skips", json::array())) {
    const int level = int_of(v, "additive_skips");
    if (level < 1 || level >= levels)
      bad("additive skip level " + std::to_string(level) + " is not between 1 and " +
          std::to_string(levels - 1));
    // The skip is added after decoder step (levels - level), which has that width.
    const int width = f.widths[levels - level - 1];
    if (skips[level - 1] != width)
      bad("additive skip of level " + std::to_string(level) + " has " +
          std::to_string(skips[level - 1]) + " channels, the decoder there " +
          std::to_string(width));
    f.additive_skip_levels.push_back(level);
  }
  return f;
}

void parse_output_scaling(const json& j, Architecture& a);

}  // namespace

const char* activation_name(Activation a) {
  switch (a) {
    case Activation::kNone:
      return "none";
    case Activation::kRelu:
      return "relu";
    case Activation::kLeakyRelu:
      return "leaky_relu";
    case Activation::kElu:
      return "elu";
    case Activation::kRelu6:
      return "relu6";
  }
  return "?";
}

Architecture Architecture::from_json(const json& j) {
  if (!j.is_object()) bad("must be a JSON object");
  Architecture a;
  a.name = value_or<std::string>(j, "name", "unnamed");
  const json input = j.value("input", json::object());
  a.input_mean = value_or<std::array<float, 3>>(input, "mean", a.input_mean);
  a.input_std = value_or<std::array<float, 3>>(input, "std", a.input_std);
  for (float s : a.input_std)
    if (!(s > 0)) bad("input.std entries must be > 0");
  const std::string colour = value_or<std::string>(input, "colour", "rgb");
  if (colour == "luma")
    a.input_colour = InputColour::kLuma;
  else if (colour != "rgb")
    bad("unknown input.colour '" + colour + "' (rgb, luma)");
  if (input.contains("standardize") && !input.at("standardize").is_null()) {
    const json& st = input.at("standardize");
    if (!st.is_object()) bad("input.standardize must be {\"mean\": M, \"std\": S} or null");
    InputStandardization z;
    z.mean = value_or<float>(st, "mean", z.mean);
    z.std = value_or<float>(st, "std", z.std);
    if (!(z.std > 0) || !std::isfinite(z.mean))
      bad("input.standardize needs a finite mean, std > 0");
    a.input_standardization = z;
  }
  a.default_longest_side = positive(j, "default_longest_side", 320);
  if (j.contains("default_size")) {
    const auto size = value_or<std::array<int, 2>>(j, "default_size", {0, 0});
    if (size[0] <= 0 || size[1] <= 0) bad("'default_size' must be [width, height] > 0");
    a.default_width = size[0];
    a.default_height = size[1];
  }
  const std::string network = value_or<std::string>(j, "network", "camconv_unet");
  if (network == "fastdepth") {
    a.network = Network::kFastDepth;
  } else if (network != "camconv_unet") {
    bad("unknown network '" + network + "' (camconv_unet, fastdepth)");
  }
  if (!j.contains("encoder")) bad("'encoder' is missing");
  a.encoder = parse_encoder(j.at("encoder"));
  const int levels = count_levels(a.encoder);
  a.size_multiple = positive(j, "size_multiple", 1 << levels);
  if (a.size_multiple % (1 << levels) != 0)
    bad("'size_multiple' must be a multiple of " + std::to_string(1 << levels));
  if (a.default_width % a.size_multiple != 0 || a.default_height % a.size_multiple != 0)
    bad("'default_size' must be a multiple of " + std::to_string(a.size_multiple));
  a.camconv = value_or<bool>(j, "camconv", a.network == Network::kCamConvUNet);

  if (!j.contains("decoder") || !j.at("decoder").is_object()) bad("'decoder' is missing");
  const json& d = j.at("decoder");
  if (a.network == Network::kFastDepth) {
    if (a.camconv) bad("the fastdepth network has no CAM-Convs");
    a.fastdepth = parse_fastdepth_decoder(d, a.encoder, levels);
    a.predictions = {LevelPrediction{true}};
    parse_output_scaling(j, a);
    return a;
  }
  a.decoder.skip_widths = int_list(d, "skip_widths", levels);
  a.decoder.widths = int_list(d, "widths", levels - 1);
  a.decoder.skip_kernel = positive(d, "skip_kernel", 3);
  if (a.decoder.skip_kernel != 1 && a.decoder.skip_kernel != 3) bad("'skip_kernel' must be 1 or 3");
  a.decoder.convs_per_level = positive(d, "convs_per_level", 1);
  const std::string up = value_or<std::string>(d, "prediction_upsampling", "upconv");
  if (up != "upconv" && up != "bilinear") bad("'prediction_upsampling' must be upconv or bilinear");
  a.decoder.upsample_prediction_upconv = up == "upconv";
  a.decoder.activation = parse_activation(value_or<std::string>(d, "activation", "relu"));
  a.decoder.leaky_slope = value_or<float>(d, "leaky_slope", 0.1f);

  if (!j.contains("predictions") || !j.at("predictions").is_array())
    bad("'predictions' must be a list, one entry per level, finest first");
  for (const auto& p : j.at("predictions")) {
    if (!p.is_array()) bad("each prediction entry is a list of heads");
    LevelPrediction lp;
    bool has_depth = false, has_conf = false;
    for (const auto& h : p) {
      const std::string name = h.is_string() ? h.get<std::string>() : "";
      if (name == "inverse_depth") {
        has_depth = true;
      } else if (name == "confidence") {
        has_conf = true;
      } else if (name == "normals") {
        lp.normals = true;
      } else {
        bad("unknown head '" + h.dump() + "' (inverse_depth, confidence, normals)");
      }
    }
    if (!has_depth || !has_conf) bad("every level predicts inverse_depth and confidence");
    a.predictions.push_back(lp);
  }
  if (a.levels() != levels)
    bad("'predictions' has " + std::to_string(a.levels()) + " entries; the encoder has " +
        std::to_string(levels) + " levels");
  bool any_normals = false;
  for (const auto& p : a.predictions) any_normals |= p.normals;
  if (!any_normals) bad("at least one level must predict normals");

  parse_output_scaling(j, a);
  return a;
}

namespace {

void parse_output_scaling(const json& j, Architecture& a) {
  if (j.contains("focal_normalization") && !j.at("focal_normalization").is_null()) {
    const float fn = value_or<float>(j, "focal_normalization", 0.f);
    if (!(fn > 0) || !std::isfinite(fn)) bad("'focal_normalization' must be > 0 or null");
    a.focal_normalization = fn;
  }
  const std::string ida = value_or<std::string>(j, "inverse_depth_activation", "linear");
  if (ida != "linear" && ida != "softplus") bad("'inverse_depth_activation': linear or softplus");
  a.inverse_depth_softplus = ida == "softplus";
}

}  // namespace

namespace {

json encoder_json(const EncoderSpec& e) {
  if (is_mobilenet(e)) {
    const bool v2 = e.type == EncoderType::kMobileNetV2;
    json blocks = json::array();
    for (const auto& b : e.blocks) {
      blocks.push_back({{"width", b.width}, {"stride", b.stride}});
      if (v2) blocks.back()["expansion"] = b.expansion;
    }
    json out = {{"type", v2 ? "mobilenet_v2" : "mobilenet_v1"},
                {"stem", {{"channels", e.stem.channels}}},
                {"activation", activation_name(e.activation)},
                {"blocks", blocks}};
    if (v2 && e.head_channels > 0) out["head_channels"] = e.head_channels;
    return out;
  }
  json stages = json::array();
  for (const auto& s : e.stages)
    stages.push_back({{"width", s.width}, {"depth", s.depth}, {"stride", s.stride}});
  return {{"type", "resnet"},
          {"stem",
           {{"channels", e.stem.channels},
            {"kernel", e.stem.kernel},
            {"stride", e.stem.stride},
            {"max_pool", e.stem.max_pool}}},
          {"block", e.block == BlockType::kBasic ? "basic" : "bottleneck"},
          {"expansion", e.expansion},
          {"bn_eps", e.bn_eps},
          {"stages", stages}};
}

json decoder_json(const Architecture& a) {
  if (a.network == Network::kFastDepth)
    return {{"widths", a.fastdepth.widths},
            {"kernel", a.fastdepth.kernel},
            {"additive_skips", a.fastdepth.additive_skip_levels},
            {"activation", activation_name(a.fastdepth.activation)}};
  const DecoderSpec& d = a.decoder;
  return {{"skip_widths", d.skip_widths},
          {"widths", d.widths},
          {"skip_kernel", d.skip_kernel},
          {"convs_per_level", d.convs_per_level},
          {"prediction_upsampling", d.upsample_prediction_upconv ? "upconv" : "bilinear"},
          {"activation", activation_name(d.activation)},
          {"leaky_slope", d.leaky_slope}};
}

}  // namespace

json Architecture::to_json() const {
  json j = {
      {"name", name},
      {"network", network == Network::kFastDepth ? "fastdepth" : "camconv_unet"},
      {"input",
       {{"mean", input_mean},
        {"std", input_std},
        {"colour", input_colour == InputColour::kLuma ? "luma" : "rgb"},
        {"standardize", input_standardization ? json{{"mean", input_standardization->mean},
                                                     {"std", input_standardization->std}}
                                              : json(nullptr)}}},
      {"size_multiple", size_multiple},
      {"default_longest_side", default_longest_side},
      {"encoder", encoder_json(encoder)},
      {"camconv", camconv},
      {"decoder", decoder_json(*this)},
      {"focal_normalization", focal_normalization ? json(*focal_normalization) : json(nullptr)},
      {"inverse_depth_activation", inverse_depth_softplus ? "softplus" : "linear"},
  };
  if (default_width > 0) j["default_size"] = {default_width, default_height};
  if (network == Network::kCamConvUNet) {
    json preds = json::array();
    for (const auto& p : predictions) {
      json heads = {"inverse_depth", "confidence"};
      if (p.normals) heads.push_back("normals");
      preds.push_back(heads);
    }
    j["predictions"] = preds;
  }
  return j;
}

}  // namespace camdepth
