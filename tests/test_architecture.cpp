// Architecture JSON: the shipped descriptions parse and give the expected networks; bad
// descriptions are rejected with a message naming the key.
#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <map>
#include <set>

#include "engine/error.h"
#include "engine/graph.h"

namespace camdepth {
namespace {

nlohmann::json load(const std::string& name) {
  std::ifstream in(std::string(CAMDEPTH_SOURCE_DIR) + "/models/arch/" + name + ".json");
  return nlohmann::json::parse(in);
}

int64_t params(const Architecture& a, const std::string& prefix) {
  int64_t total = 0;
  for (const ParamSpec& s : parameter_specs(a)) {
    if (s.name.rfind(prefix, 0) != 0 || s.name.find("running_") != std::string::npos) continue;
    int64_t c = 1;
    for (int d : s.shape) c *= d;
    total += c;
  }
  return total;
}

// An edit of a shipped description that must be refused, with a message holding `needle`.
struct BadEdit {
  std::function<void(nlohmann::json&)> edit;
  std::string needle;
};

void expect_rejected(const std::string& base, const std::vector<BadEdit>& cases) {
  for (const BadEdit& c : cases) {
    nlohmann::json j = load(base);
    c.edit(j);
    try {
      Architecture::from_json(j);
      ADD_FAILURE() << "accepted " << j.dump();
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidModel);
      EXPECT_NE(std::string(e.what()).find(c.needle), std::string::npos) << e.what();
    }
  }
}

TEST(Architecture, ResNetEncodersHaveTorchvisionSizes) {
  // torchvision's resnet18/34/50 without the classifier (fc: 513000 / 2049000 parameters).
  EXPECT_EQ(params(Architecture::from_json(load("resnet18")), "encoder."), 11689512 - 513000);
  EXPECT_EQ(params(Architecture::from_json(load("resnet34")), "encoder."), 21797672 - 513000);
  EXPECT_EQ(params(Architecture::from_json(load("resnet50")), "encoder."), 25557032 - 2049000);
}

TEST(Architecture, RoundTripsThroughJson) {
  for (const char* n :
       {"small", "resnet18", "resnet34", "resnet50", "fastdepth-unet", "fastdepth"}) {
    const Architecture a = Architecture::from_json(load(n));
    EXPECT_EQ(Architecture::from_json(a.to_json()).to_json(), a.to_json()) << n;
  }
  nlohmann::json j = load("fastdepth-unet");
  j["input"]["colour"] = "luma";
  j["input"]["standardize"] = {{"mean", 0.46}, {"std", 0.225}};
  const Architecture luma = Architecture::from_json(j);
  EXPECT_EQ(luma.input_colour, InputColour::kLuma);
  ASSERT_TRUE(luma.input_standardization.has_value());
  EXPECT_FLOAT_EQ(luma.input_standardization->std, 0.225f);
  const Architecture again = Architecture::from_json(luma.to_json());
  EXPECT_EQ(again.input_colour, InputColour::kLuma);
  ASSERT_TRUE(again.input_standardization.has_value());
  EXPECT_FLOAT_EQ(again.input_standardization->mean, 0.46f);
  EXPECT_EQ(Architecture::from_json(load("fastdepth-unet")).input_colour, InputColour::kRgb);
}

TEST(Architecture, GraphHasFiveLevelsAndCamConvsOnEverySkip) {
  const Architecture a = Architecture::from_json(load("small"));
  EXPECT_EQ(a.levels(), 5);
  const Graph g = build_graph(a, 1, 192, 256);
  int maps = 0;
  for (const Node& nd : g.nodes) maps += nd.kind == OpKind::kCamMaps;
  EXPECT_EQ(maps, 5);
  EXPECT_EQ(g.tensors[g.depth_output].w, 128);   // the finest prediction is at 1/2
  EXPECT_EQ(g.tensors[g.normals_output].w, 32);  // normals only at the three coarsest levels
  Architecture off = a;
  off.camconv = false;
  maps = 0;
  for (const Node& nd : build_graph(off, 1, 192, 256).nodes) maps += nd.kind == OpKind::kCamMaps;
  EXPECT_EQ(maps, 0);
}

TEST(Architecture, RejectsBadDescriptions) {
  const std::vector<BadEdit> cases = {
      {[](auto& j) { j.erase("encoder"); }, "encoder"},
      {[](auto& j) { j["encoder"]["block"] = "dense"; }, "dense"},
      {[](auto& j) { j["encoder"]["stages"][0]["width"] = -3; }, "width"},
      {[](auto& j) { j["encoder"]["stages"][1]["stride"] = 3; }, "stride"},
      {[](auto& j) {
         j["decoder"]["skip_widths"] = {32, 32};
       },
       "skip_widths"},
      {[](auto& j) { j["decoder"]["widths"] = "wide"; }, "widths"},
      {[](auto& j) { j["decoder"]["activation"] = "gelu"; }, "gelu"},
      {[](auto& j) { j["predictions"].erase(0); }, "predictions"},
      {[](auto& j) { j["predictions"][0] = {"inverse_depth"}; }, "confidence"},
      {[](auto& j) {
         j["predictions"][4] = {"inverse_depth", "confidence", "albedo"};
       },
       "albedo"},
      {[](auto& j) { j["focal_normalization"] = -1; }, "focal_normalization"},
      {[](auto& j) { j["size_multiple"] = 48; }, "size_multiple"},
      {[](auto& j) {
         j["input"]["std"] = {1, 0, 1};
       },
       "std"},
      {[](auto& j) { j["input"]["colour"] = "hsv"; }, "hsv"},
      {[](auto& j) { j["input"]["standardize"] = 0.5; }, "standardize"},
      {[](auto& j) {
         j["input"]["standardize"] = {{"mean", 0.5}, {"std", 0}};
       },
       "standardize"},
      {[](auto& j) { j["default_longest_side"] = "big"; }, "default_longest_side"},
      // Numbers past an int or a float (found by fuzz_architecture: undefined behaviour).
      {[](auto& j) { j["encoder"]["stem"]["kernel"] = 6.7e70; }, "kernel"},
      {[](auto& j) { j["encoder"]["stem"]["channels"] = 1ll << 40; }, "channels"},
      {[](auto& j) { j["encoder"]["stem"]["kernel"] = 3.5; }, "kernel"},
      {[](auto& j) { j["decoder"]["leaky_slope"] = 1e300; }, "leaky_slope"},
      {[](auto& j) { j["decoder"]["widths"][0] = 1ull << 63; }, "widths"},
  };
  expect_rejected("small", cases);
}

TEST(Architecture, FastDepthHasTheDocumentedLayers) {
  // fastdepth_nyu.md: 76 tensors, 1,352,225 parameters, a 1x224x224 depth output.
  const Architecture a = Architecture::from_json(load("fastdepth"));
  EXPECT_EQ(parameter_specs(a).size(), 76u);
  EXPECT_EQ(params(a, ""), 1352225);
  const Graph g = build_graph(a, 1, 224, 224);
  EXPECT_EQ(g.tensors[g.depth_output].w, 224);
  EXPECT_EQ(g.depth_output, g.normals_output);
  EXPECT_EQ(a.default_width, 224);
  // The U-Net on the same encoder takes exactly FastDepth's encoder tensors.
  const Architecture u = Architecture::from_json(load("fastdepth-unet"));
  std::set<std::string> encoder;
  for (const ParamSpec& s : parameter_specs(u))
    if (s.name.rfind("encoder.", 0) == 0) encoder.insert(s.name);
  std::set<std::string> fastdepth_encoder;
  for (const ParamSpec& s : parameter_specs(a))
    if (s.name.rfind("encoder.", 0) == 0) fastdepth_encoder.insert(s.name);
  EXPECT_EQ(encoder, fastdepth_encoder);
}

TEST(Architecture, MobileNetV2EncoderHasTheDocumentedLayers) {
  // mobilenet_v2_imagenet.md: 106 tensors and 3,489,097 parameters, of which the classifier
  // (1001 x 1280 + 1001) is no part of the encoder.
  const Architecture a = Architecture::from_json(load("mobilenetv2-unet"));
  int encoder_tensors = 0;
  for (const ParamSpec& s : parameter_specs(a)) encoder_tensors += s.name.rfind("encoder.", 0) == 0;
  EXPECT_EQ(encoder_tensors, 106 - 2);
  EXPECT_EQ(params(a, "encoder."), 3489097 - (1001 * 1280 + 1001));
  // Skips at 1/2 .. 1/32 of 224: features.1, 3, 6, 13 and the last 1x1 (features.18).
  const Graph g = build_graph(a, 1, 224, 224);
  std::map<std::string, std::array<int, 3>> shapes;
  // The features' own segment: a skip's CAM-Conv maps are a segment before them.
  for (const TensorDef& t : g.tensors) shapes[t.name] = {t.segments.back().channels, t.h, t.w};
  EXPECT_EQ(shapes.at("encoder.features.0.conv"), (std::array<int, 3>{32, 112, 112}));
  EXPECT_EQ(shapes.at("encoder.features.3.project"), (std::array<int, 3>{24, 56, 56}));
  EXPECT_EQ(shapes.at("encoder.features.13.project"), (std::array<int, 3>{96, 14, 14}));
  EXPECT_EQ(shapes.at("encoder.features.17.project"), (std::array<int, 3>{320, 7, 7}));
  int residuals = 0;
  for (const Node& nd : g.nodes)
    residuals += nd.residual.tensor >= 0 && nd.name.rfind("encoder.", 0) == 0;
  EXPECT_EQ(residuals, 10);  // the table's features.N.add rows
}

TEST(Architecture, RejectsBadFastDepthDescriptions) {
  const std::vector<BadEdit> cases = {
      {[](auto& j) { j["network"] = "transformer"; }, "transformer"},
      {[](auto& j) { j["encoder"]["type"] = "mobilenet_v9"; }, "mobilenet_v9"},
      {[](auto& j) { j["encoder"]["blocks"][1]["stride"] = 4; }, "stride"},
      {[](auto& j) { j["encoder"]["activation"] = "swish"; }, "swish"},
      {[](auto& j) { j["decoder"]["additive_skips"] = {4}; }, "additive skip of level 4"},
      {[](auto& j) { j["decoder"]["additive_skips"] = {0}; }, "level 0"},
      {[](auto& j) { j["decoder"]["kernel"] = 4; }, "odd"},
      {[](auto& j) { j["camconv"] = true; }, "CAM-Convs"},
      {[](auto& j) {
         j["default_size"] = {224, 100};
       },
       "default_size"},
  };
  expect_rejected("fastdepth", cases);
}

TEST(Architecture, GraphRejectsSizesOffTheMultiple) {
  const Architecture a = Architecture::from_json(load("small"));
  EXPECT_THROW(build_graph(a, 1, 100, 96), Error);
  EXPECT_NO_THROW(build_graph(a, 1, 96, 128));
}

}  // namespace
}  // namespace camdepth
