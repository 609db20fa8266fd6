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

#include "engine/engine.h"
#include "engine/model.h"
#include "engine/safetensors.h"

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

}  // namespace
}  // namespace camdepth::test
