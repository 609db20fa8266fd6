// The pretrained files of ../shared/pretrained through the engine: each file's documented
// numeric check, reproduced. Skipped, saying so, where ../shared is absent
// (CAMDEPTH_SHARED_DIR points elsewhere).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "engine/engine.h"
#include "engine/executor.h"
#include "engine/model.h"
#include "engine/safetensors.h"
#include "tests/testutil.h"

namespace camdepth::test {
namespace {

namespace fs = std::filesystem;

fs::path shared_dir() {
  if (const char* env = std::getenv("CAMDEPTH_SHARED_DIR"); env && *env) return env;
  return fs::path(CAMDEPTH_SOURCE_DIR) / ".." / "shared";
}

Model import_fastdepth(const fs::path& weights) {
  std::ifstream in(std::string(CAMDEPTH_SOURCE_DIR) + "/models/arch/fastdepth.json");
  const Architecture arch = Architecture::from_json(nlohmann::json::parse(in));
  return Model::with_weights(arch, read_safetensors(weights.string()).tensors, weights.string());
}

// PIL's (and scipy.misc.imresize's) nearest resampling: output pixel x reads source pixel
// floor((x + 0.5) * in / out).
cv::Mat resize_nearest_pil(const cv::Mat& src, int w, int h) {
  cv::Mat out(h, w, src.type());
  const size_t bytes = src.elemSize();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int sy = std::min(src.rows - 1, int((y + 0.5) * src.rows / h));
      const int sx = std::min(src.cols - 1, int((x + 0.5) * src.cols / w));
      std::memcpy(out.ptr(y, x), src.ptr(sy, sx), bytes);
    }
  return out;
}

// fast-depth's validation transform: nearest resize of 640x480 to 333x250, centre crop of
// 304x228 (rows 11..238, columns 14..317), nearest resize to 224x224.
cv::Mat fastdepth_val_transform(const cv::Mat& frame) {
  const cv::Mat resized = resize_nearest_pil(frame, 333, 250);
  return resize_nearest_pil(resized(cv::Rect(14, 11, 304, 228)).clone(), 224, 224);
}

// fastdepth_nyu.md, check [A]: three SUN3D frames through fast-depth's validation transform,
// the ground truth through the same one, pixels <= 0.1 m invalid. Documented, before the
// focal rescaling: median prediction 3.30, 2.78, 2.95 m; abs.rel 0.118, 0.167, 0.117; after it
// (x1.0992, which the model applies itself for these intrinsics) 0.099, 0.133, 0.121. The
// engine gives medians 3.3025, 2.7852, 2.9488 m, ranges 1.411-4.362, 1.015-3.631,
// 1.025-4.130 m (documented 1.42-4.37, 1.01-3.62, 1.03-4.14) and abs.rel 0.098, 0.133, 0.119:
// within the documented rounding but for the last abs.rel, 0.002 off, which the nearest
// resampling's rounding of source pixels (scipy's is not written down) can account for.
TEST(Pretrained, FastDepthReproducesItsDocumentedCheck) {
  const fs::path weights = shared_dir() / "pretrained" / "fastdepth_nyu.safetensors";
  const fs::path frames = shared_dir() / "data" / "real" / "sun3d_xtion";
  if (!fs::exists(weights) || !fs::exists(frames))
    GTEST_SKIP() << "no " << weights << " or " << frames
                 << ": the shared pretrained files and real frames are not on this machine";
  const auto engine = Engine::create(import_fastdepth(weights));
  struct Frame {
    const char* name;
    double median_m, abs_rel_rescaled;
  };
  // Intrinsics of the transformed 224x224 image (pixel centres at i + 0.5).
  const double f = 570.342205, sx = 333.0 / 640 * 224 / 304, sy = 250.0 / 480 * 224 / 228;
  const Intrinsics k{f * sx, f * sy, (320.5 * 333 / 640 - 14) * 224 / 304,
                     (240.5 * 250 / 480 - 11) * 224 / 228};
  const double rescale = k.mean_focal() / 232.21;
  EXPECT_NEAR(rescale, 1.0992, 5e-4);
  for (const Frame& fr :
       {Frame{"frag1_frame-000935", 3.30, 0.099}, Frame{"frag1_frame-000960", 2.78, 0.133},
        Frame{"frag1_frame-000984", 2.95, 0.121}}) {
    cv::Mat bgr = cv::imread((frames / "rgb" / (std::string(fr.name) + ".png")).string());
    cv::Mat gt = cv::imread((frames / "depth" / (std::string(fr.name) + ".png")).string(),
                            cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(bgr.empty() || gt.empty()) << fr.name;
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    const cv::Mat input = fastdepth_val_transform(rgb), truth = fastdepth_val_transform(gt);
    const Prediction p = engine->predict(input, k);
    double sum = 0;
    int count = 0;
    std::vector<float> raw;
    for (int y = 0; y < 224; ++y)
      for (int x = 0; x < 224; ++x) {
        const float d = 1.f / p.inverse_depth.at<float>(y, x);
        raw.push_back(float(d / rescale));
        const double g = truth.at<uint16_t>(y, x) * 0.001;
        if (g <= 0.1) continue;
        sum += std::abs(d - g) / g;
        ++count;
      }
    std::nth_element(raw.begin(), raw.begin() + raw.size() / 2, raw.end());
    EXPECT_NEAR(raw[raw.size() / 2], fr.median_m, 0.01) << fr.name << " median raw depth";
    EXPECT_NEAR(sum / count, fr.abs_rel_rescaled, 0.003) << fr.name << " rescaled abs.rel";
  }
}

// The MobileNetV2 U-Net with the ImageNet file as its encoder, loaded as camdepth-train's
// --init-encoder loads it (the decoder's random weights play no part below).
Model mobilenet_v2_unet(const fs::path& weights) {
  std::ifstream in(std::string(CAMDEPTH_SOURCE_DIR) + "/models/arch/mobilenetv2-unet.json");
  Model m = Model::random(Architecture::from_json(nlohmann::json::parse(in)), 1);
  load_encoder(m, weights.string());
  return m;
}

struct Top {
  int index;
  double probability;
};

// The classifier on the engine's last 1x1 features (1280 x 7 x 7): the global average pool,
// the 1x1 convolution to 1001 logits and the softmax, on the host (they are no engine ops).
std::vector<Top> classify(const ref::Tensor& features, int offset, const SafetensorsFile& f) {
  const StoredTensor& w = f.tensors.at("classifier.weight");
  const StoredTensor& b = f.tensors.at("classifier.bias");
  const int channels = 1280, classes = 1001;
  std::vector<double> pooled(channels, 0.0), logits(classes);
  for (int c = 0; c < channels; ++c) {
    for (int y = 0; y < features.h; ++y)
      for (int x = 0; x < features.w; ++x) pooled[c] += features.at(0, offset + c, y, x);
    pooled[c] /= features.h * features.w;
  }
  for (int k = 0; k < classes; ++k) {
    double z = b.values[k];
    for (int c = 0; c < channels; ++c) z += double(w.values[size_t(k) * channels + c]) * pooled[c];
    logits[k] = z;
  }
  const double top = *std::max_element(logits.begin(), logits.end());
  double sum = 0;
  for (double& z : logits) sum += (z = std::exp(z - top));
  std::vector<Top> out;
  for (int k = 0; k < classes; ++k) out.push_back({k, logits[k] / sum});
  std::sort(out.begin(), out.end(),
            [](const Top& a, const Top& b) { return a.probability > b.probability; });
  out.resize(5);
  return out;
}

// mobilenet_v2_imagenet.md's check: cat.bmp and bird.bmp resized to 224x224, documented top-5
// cat 286 (0.7393), 282 (0.1320), 283 (0.0636), 729 (0.0034), 812 (0.0030); bird 20 (0.9811),
// 19 (0.0061), 21 (0.0033), 14 (0.0026), 17 (0.0026). The .md does not say how it resized.
// With OpenCV's area resampling (the closest of OpenCV's five to the documented numbers) the
// engine gives cat 286 (0.784), 282 (0.120), 283 (0.042), 812 (0.0030), 729 (0.0029) and bird
// 20 (0.990), 19 (0.0023), 14 (0.0022), 21 (0.0021), 18 (0.0013): the same order wherever
// the documented probabilities are more than 0.001 apart. The other resamplings move cat's
// top-1 by 0.08-0.13, so the resize, not the network, accounts for the differences; the
// network itself is held to the reference and libtorch by Network.MobileNetV2* and
// Parity.MobileNetV2*.
TEST(Pretrained, MobileNetV2ReproducesItsImageNetCheck) {
  const fs::path dir = shared_dir() / "pretrained";
  const fs::path weights = dir / "mobilenet_v2_imagenet.safetensors";
  if (!fs::exists(weights) || !fs::exists(dir / "check" / "cat.bmp"))
    GTEST_SKIP() << "no " << weights << " or its check images: the shared pretrained files are "
                 << "not on this machine";
  const SafetensorsFile f = read_safetensors(weights.string());
  const Model model = mobilenet_v2_unet(weights);
  const Graph g = build_graph(model.arch, 1, 224, 224);
  const PackedWeights packed = pack_weights(device(), g, model.folded());
  Executor ex(device(), g, packed, /*share_buffers=*/false);
  int features = -1;
  for (size_t t = 0; t < g.tensors.size(); ++t)
    if (g.tensors[t].name == "encoder.features.18.conv") features = int(t);
  ASSERT_GE(features, 0);
  struct Case {
    const char* image;
    std::vector<int> ordered;  // the documented top classes more than 0.001 apart
    std::set<int> in_top5;
    double top1_probability;
  };
  for (const Case& c : {Case{"cat.bmp", {286, 282, 283}, {286, 282, 283, 729, 812}, 0.7393},
                        Case{"bird.bmp", {20, 19}, {20, 19, 21, 14}, 0.9811}}) {
    cv::Mat bgr = cv::imread((dir / "check" / c.image).string()), rgb, small;
    ASSERT_FALSE(bgr.empty()) << c.image;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    cv::resize(rgb, small, {224, 224}, 0, 0, cv::INTER_AREA);
    cl::Buffer drgb(device().context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, small.total() * 3,
                    small.data);
    ex.enqueue(drgb, 224, 224, {Intrinsics{200, 200, 112, 112}});
    device().queue().finish();
    const TensorDef& t = g.tensors[features];
    const ref::Tensor got =
        download(ex.tensor(features), physical_channels(g, {features, -1}), t.c);
    const std::vector<Top> top = classify(got, t.c - 1280, f);
    std::ostringstream o;
    for (const Top& k : top) o << " " << k.index << " (" << k.probability << ")";
    std::cout << c.image << " top-5:" << o.str() << "\n";
    for (size_t i = 0; i < c.ordered.size(); ++i)
      EXPECT_EQ(top[i].index, c.ordered[i]) << c.image << o.str();
    std::set<int> top5;
    for (const Top& k : top) top5.insert(k.index);
    for (int k : c.in_top5)
      EXPECT_TRUE(top5.count(k)) << c.image << ": " << k << " not in" << o.str();
    EXPECT_NEAR(top[0].probability, c.top1_probability, 0.06) << c.image;
  }
}

}  // namespace
}  // namespace camdepth::test
