// camdepth consistency: one scene through six cameras made by cropping (which moves the
// principal point and shrinks the sensor) and resizing (which changes the focal length). A
// model that honours the intrinsics predicts the same metric depth through all of them.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "data/augment.h"
#include "data/sample.h"
#include "engine/engine.h"
#include "eval/metrics.h"
#include "tools/camdepth/commands.h"

namespace camdepth::cli {
namespace {

struct DerivedCamera {
  std::string name;
  // Crop of the original as fractions of its size, then a resize factor.
  double x, y, w, h, resize;
};

const std::vector<DerivedCamera>& cameras() {
  static const std::vector<DerivedCamera> c = {
      {"full image", 0, 0, 1, 1, 1},
      {"centre crop 75%", 0.125, 0.125, 0.75, 0.75, 1},
      {"top-left crop 60%", 0, 0, 0.6, 0.6, 1},
      {"bottom-right crop 60%", 0.4, 0.4, 0.6, 0.6, 1},
      {"resize 50%", 0, 0, 1, 1, 0.5},
      {"right crop 70%, resize 60%", 0.3, 0.15, 0.7, 0.7, 0.6},
  };
  return c;
}

data::Sample derive(const data::Sample& s, const DerivedCamera& c) {
  const int W = s.rgb.cols, H = s.rgb.rows;
  const cv::Rect r(int(std::lround(c.x * W)), int(std::lround(c.y * H)), int(std::lround(c.w * W)),
                   int(std::lround(c.h * H)));
  data::Sample out = data::crop(s, r & cv::Rect(0, 0, W, H));
  return c.resize == 1 ? out : data::rescale(out, c.resize);
}

// Median of predicted / true depth over the valid pixels; NaN when none is valid.
double median_ratio(const cv::Mat& pred, const cv::Mat& gt, const eval::Protocol& p) {
  std::vector<float> r;
  for (int y = 0; y < gt.rows; ++y)
    for (int x = 0; x < gt.cols; ++x) {
      const float g = gt.at<float>(y, x);
      if (g >= p.min_depth && g <= p.max_depth) r.push_back(pred.at<float>(y, x) / g);
    }
  if (r.empty()) return std::nan("");
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  return r[r.size() / 2];
}

cv::Mat predicted_depth(Engine& engine, const data::Sample& s) {
  return eval::depth_from_inverse(engine.predict(s.rgb, s.k).inverse_depth);
}

struct CameraStats {
  double log_ratio_sum = 0;  // of the median ratio, over images
  eval::Accumulator metrics;
};

std::string fixed(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

int consistency(const Args& a) {
  eval::Protocol p;
  p.max_depth = 20;
  if (a.has("min-depth")) p.min_depth = a.number("min-depth");
  if (a.has("max-depth")) p.max_depth = a.number("max-depth");
  if (!(p.min_depth > 0) || !(p.max_depth > p.min_depth))
    throw UsageError("need 0 < min-depth < max-depth");
  EngineOptions opt;
  opt.device = a.get("device");
  opt.cache_dir = a.get("cache-dir");
  const auto engine = Engine::create(a.need("model"), opt);
  const auto ds = data::open_dataset(a.need("data"));
  const size_t n =
      std::min(ds->size(), a.has("limit") ? size_t(a.integer("limit", 1, 1 << 30)) : ds->size());

  std::vector<CameraStats> stats(cameras().size());
  double spread_sum = 0;  // per image: max / min of the median ratio over the cameras
  size_t images = 0;
  for (size_t i = 0; i < n; ++i) {
    const data::Sample base = ds->get(i);
    std::vector<double> ratios(cameras().size());
    std::vector<eval::Metrics> metrics(cameras().size());
    bool valid = true;  // an image counts only when every camera sees valid ground truth
    for (size_t c = 0; c < cameras().size() && valid; ++c) {
      const data::Sample s = derive(base, cameras()[c]);
      const cv::Mat pred = predicted_depth(*engine, s);
      ratios[c] = median_ratio(pred, s.depth, p);
      valid = eval::image_metrics(pred, s.depth, p, metrics[c]) && std::isfinite(ratios[c]);
    }
    std::cerr << "\r" << i + 1 << "/" << n << std::flush;
    if (!valid) continue;
    for (size_t c = 0; c < cameras().size(); ++c) {
      stats[c].log_ratio_sum += std::log(ratios[c]);
      stats[c].metrics.add(cameras()[c].name, metrics[c]);
    }
    spread_sum += *std::max_element(ratios.begin(), ratios.end()) /
                  *std::min_element(ratios.begin(), ratios.end());
    ++images;
  }
  std::cerr << "\n";
  if (images == 0) {
    std::cerr << "camdepth: no image had valid ground truth through all six cameras\n";
    return 1;
  }

  nlohmann::json j = {{"model", engine->info().model_id}, {"images", images}};
  std::ostringstream md;
  md << "| camera | median pred/true | abs.rel | δ<1.25 |\n|---|---|---|---|\n";
  double lo = 1e30, hi = 0;
  for (size_t c = 0; c < cameras().size(); ++c) {
    const double ratio = std::exp(stats[c].log_ratio_sum / images);
    const eval::Metrics m = stats[c].metrics.overall();
    const double abs_rel = m.abs_rel, d1 = m.d1;
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
    md << "| " << cameras()[c].name << " | " << fixed(ratio, 3) << " | " << fixed(abs_rel, 3)
       << " | " << fixed(d1, 3) << " |\n";
    j["cameras"].push_back(
        {{"camera", cameras()[c].name}, {"median_ratio", ratio}, {"abs_rel", abs_rel}, {"d1", d1}});
  }
  const double per_image_spread = spread_sum / images;
  md << "\nSpread of the median ratio over the six cameras: " << fixed(hi / lo, 3)
     << " (max/min of the per-camera geometric means), " << fixed(per_image_spread, 3)
     << " (max/min per image, averaged over " << images << " images).\n";
  j["spread_of_means"] = hi / lo;
  j["mean_per_image_spread"] = per_image_spread;
  std::cout << md.str();
  if (a.has("json")) std::ofstream(a.get("json")) << j.dump(2) << "\n";
  if (a.has("markdown")) std::ofstream(a.get("markdown")) << md.str();
  return 0;
}

}  // namespace

Command consistency_command() {
  return {"consistency",
          "camera consistency: a model's median scale over six crops and resizes of each frame",
          "A camera-aware model keeps its scale when the same scene comes through another "
          "camera; the report gives max/min of the median scale over the six cameras.",
          {},
          {{"model", "M.safetensors", "the model file", true},
           data_option(),
           limit_option(),
           {"min-depth", "A", "the nearest depth scored, in metres"},
           {"max-depth", "B", "the farthest depth scored, in metres (20)"},
           device_option(),
           cache_dir_option(),
           json_option(),
           markdown_option()},
          consistency};
}

}  // namespace camdepth::cli
