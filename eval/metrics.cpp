#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <vector>

#include "engine/error.h"

namespace camdepth::eval {

Protocol preset(const std::string& name) {
  Protocol p;
  if (name == "nyu") {
    p.max_depth = 10;
    p.crop = Protocol::Crop::kEigen;
  } else if (name == "kitti") {
    p.max_depth = 80;
    p.crop = Protocol::Crop::kGarg;
  } else if (name != "none") {
    fail(ErrorKind::kInvalidArgument, "unknown preset '" + name + "' (nyu, kitti, none)");
  }
  return p;
}

namespace {

// The crops as fractions of the image, so they apply at any resolution: Eigen's NYU crop
// (rows 45..471, columns 41..601 of 480x640) and Garg's KITTI crop.
cv::Rect crop_rect(Protocol::Crop c, cv::Size s) {
  double y0 = 0, y1 = 1, x0 = 0, x1 = 1;
  if (c == Protocol::Crop::kEigen)
    y0 = 45.0 / 480, y1 = 471.0 / 480, x0 = 41.0 / 640, x1 = 601.0 / 640;
  if (c == Protocol::Crop::kGarg)
    y0 = 0.40810811, y1 = 0.99189189, x0 = 0.03594771, x1 = 0.96405229;
  const int a = int(y0 * s.height), b = int(y1 * s.height), l = int(x0 * s.width),
            r = int(x1 * s.width);
  return {l, a, std::max(1, r - l), std::max(1, b - a)};
}

}  // namespace

bool image_metrics(const cv::Mat& pred, const cv::Mat& gt, const Protocol& p, Metrics& m) {
  if (pred.size() != gt.size() || pred.type() != CV_32F || gt.type() != CV_32F)
    fail(ErrorKind::kInvalidArgument,
         "metrics need CV_32F prediction and ground truth of one size");
  const cv::Rect roi = crop_rect(p.crop, gt.size());
  double n = 0, abs_rel = 0, sq_rel = 0, se = 0, se_log = 0, sum_d = 0, sum_d2 = 0, l1_inv = 0;
  double d1 = 0, d2 = 0, d3 = 0;
  for (int y = roi.y; y < roi.y + roi.height; ++y)
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      const double g = gt.at<float>(y, x);
      if (!(g > p.min_depth && g < p.max_depth)) continue;
      // Predictions are clamped to the evaluated range, as is customary.
      const double q = std::clamp(double(pred.at<float>(y, x)), p.min_depth, p.max_depth);
      const double d = std::log(q) - std::log(g);
      n += 1;
      abs_rel += std::abs(q - g) / g;
      sq_rel += (q - g) * (q - g) / g;
      se += (q - g) * (q - g);
      se_log += d * d;
      sum_d += d;
      sum_d2 += d * d;
      l1_inv += std::abs(1 / q - 1 / g);
      const double ratio = std::max(q / g, g / q);
      d1 += ratio < 1.25;
      d2 += ratio < 1.25 * 1.25;
      d3 += ratio < 1.25 * 1.25 * 1.25;
    }
  if (n == 0) return false;
  m.abs_rel = abs_rel / n;
  m.sq_rel = sq_rel / n;
  m.rmse = std::sqrt(se / n);
  m.rmse_log = std::sqrt(se_log / n);
  m.sc_inv = std::sqrt(std::max(0.0, sum_d2 / n - (sum_d / n) * (sum_d / n)));
  m.l1_inv = l1_inv / n;
  m.d1 = d1 / n;
  m.d2 = d2 / n;
  m.d3 = d3 / n;
  m.images = 1;
  m.pixels = n;
  return true;
}

namespace {

void accumulate(Metrics& sum, const Metrics& m) {
  sum.abs_rel += m.abs_rel;
  sum.sq_rel += m.sq_rel;
  sum.rmse += m.rmse;
  sum.rmse_log += m.rmse_log;
  sum.sc_inv += m.sc_inv;
  sum.l1_inv += m.l1_inv;
  sum.d1 += m.d1;
  sum.d2 += m.d2;
  sum.d3 += m.d3;
  sum.images += m.images;
  sum.pixels += m.pixels;
}

}  // namespace

void Accumulator::add(const std::string& group, const Metrics& image) {
  accumulate(sums_[group], image);
  accumulate(total_, image);
}

Metrics Accumulator::mean(const Metrics& s) {
  Metrics m = s;
  const double n = std::max<size_t>(1, s.images);
  m.abs_rel /= n;
  m.sq_rel /= n;
  m.rmse /= n;
  m.rmse_log /= n;
  m.sc_inv /= n;
  m.l1_inv /= n;
  m.d1 /= n;
  m.d2 /= n;
  m.d3 /= n;
  return m;
}

Metrics Accumulator::overall() const { return mean(total_); }

nlohmann::json to_json(const Metrics& m) {
  return {{"abs_rel", m.abs_rel},   {"sq_rel", m.sq_rel},   {"rmse", m.rmse},
          {"rmse_log", m.rmse_log}, {"sc_inv", m.sc_inv},   {"l1_inv", m.l1_inv},
          {"delta_1.25", m.d1},     {"delta_1.25^2", m.d2}, {"delta_1.25^3", m.d3},
          {"images", m.images},     {"pixels", m.pixels}};
}

double median_valid_depth(const cv::Mat& gt, const Protocol& p) {
  const cv::Rect roi = crop_rect(p.crop, gt.size());
  std::vector<float> valid;
  for (int y = roi.y; y < roi.y + roi.height; ++y)
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      const float g = gt.at<float>(y, x);
      if (g > p.min_depth && g < p.max_depth) valid.push_back(g);
    }
  if (valid.empty()) return 0;
  std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
  return valid[valid.size() / 2];
}

std::string markdown_table(const Accumulator& a, const std::string& predictor) {
  std::ostringstream o;
  o << "| camera | images | abs.rel | sq.rel | rmse | rmse.log | sc.inv | l1.inv | δ<1.25 | "
       "δ<1.25² | δ<1.25³ |\n"
    << "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  auto row = [&](const std::string& name, const Metrics& m) {
    o << "| " << name << " | " << m.images << std::fixed << std::setprecision(3) << " | "
      << m.abs_rel << " | " << m.sq_rel << " | " << m.rmse << " | " << m.rmse_log << " | "
      << m.sc_inv << " | " << m.l1_inv << " | " << m.d1 << " | " << m.d2 << " | " << m.d3 << " |\n";
  };
  const std::string suffix = predictor.empty() ? "" : " — " + predictor;
  for (const auto& [g, s] : a.groups()) row(g + suffix, Accumulator::mean(s));
  row("**all**" + suffix, a.overall());
  return o.str();
}

cv::Mat depth_from_inverse(const cv::Mat& inverse_depth) {
  cv::Mat clamped;
  cv::max(inverse_depth, 1e-6, clamped);
  return 1.0 / clamped;
}

}  // namespace camdepth::eval
