#include "data/augment.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"

namespace camdepth::data {

Sample rescale(const Sample& s, double f) {
  Sample o = s;
  const cv::Size size(std::max(1, int(std::lround(s.rgb.cols * f))),
                      std::max(1, int(std::lround(s.rgb.rows * f))));
  const double sx = double(size.width) / s.rgb.cols, sy = double(size.height) / s.rgb.rows;
  cv::resize(s.rgb, o.rgb, size, 0, 0, f < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  cv::resize(s.depth, o.depth, size, 0, 0, cv::INTER_NEAREST);
  o.k = {s.k.fx * sx, s.k.fy * sy, s.k.cx * sx, s.k.cy * sy};
  return o;
}

Sample crop(const Sample& s, cv::Rect r) {
  if ((r & cv::Rect(0, 0, s.rgb.cols, s.rgb.rows)) != r)
    fail(ErrorKind::kInvalidArgument, "crop outside the image");
  Sample o = s;
  o.rgb = s.rgb(r).clone();
  o.depth = s.depth(r).clone();
  o.k.cx = s.k.cx - r.x;
  o.k.cy = s.k.cy - r.y;
  return o;
}

Sample mirror(const Sample& s) {
  Sample o = s;
  cv::flip(s.rgb, o.rgb, 1);
  cv::flip(s.depth, o.depth, 1);
  o.k.cx = s.rgb.cols - s.k.cx;  // continuous coordinates: x -> W - x
  return o;
}

ColourJitter random_colour_jitter(std::mt19937_64& rng) {
  auto log_uniform = [&](double lo, double hi) {
    return std::exp(std::uniform_real_distribution<double>(std::log(lo), std::log(hi))(rng));
  };
  ColourJitter j;
  j.brightness = log_uniform(kMinBrightness, kMaxBrightness);
  j.contrast = log_uniform(kMinContrast, kMaxContrast);
  j.saturation = log_uniform(kMinSaturation, kMaxSaturation);
  return j;
}

Sample jitter_colour(const Sample& s, const ColourJitter& j) {
  if (s.rgb.type() != CV_8UC3) fail(ErrorKind::kInvalidArgument, "colour jitter needs 8-bit RGB");
  cv::Mat x, luma;
  s.rgb.convertTo(x, CV_32FC3, j.brightness);
  cv::cvtColor(x, luma, cv::COLOR_RGB2GRAY);  // Rec. 601 luma
  x.convertTo(x, CV_32F, j.contrast, (1 - j.contrast) * cv::mean(luma)[0]);
  cv::cvtColor(x, luma, cv::COLOR_RGB2GRAY);
  cv::cvtColor(luma, luma, cv::COLOR_GRAY2RGB);
  cv::addWeighted(x, j.saturation, luma, 1 - j.saturation, 0, x);
  Sample o = s;
  o.rgb = cv::Mat();            // shares the input's pixels until replaced
  x.convertTo(o.rgb, CV_8UC3);  // rounds and saturates to [0, 255]
  return o;
}

Sample random_crop(const Sample& s, cv::Size size, double min_scale, double max_scale,
                   std::mt19937_64& rng) {
  const double cover = std::max(double(size.width) / s.rgb.cols, double(size.height) / s.rgb.rows);
  const double f = cover * std::uniform_real_distribution<double>(
                               min_scale, std::max(min_scale, max_scale))(rng);
  Sample r = rescale(s, f * 1.0001);  // rounding never leaves the crop short of pixels
  const int x = std::uniform_int_distribution<int>(0, std::max(0, r.rgb.cols - size.width))(rng);
  const int y = std::uniform_int_distribution<int>(0, std::max(0, r.rgb.rows - size.height))(rng);
  return crop(r, {x, y, size.width, size.height});
}

}  // namespace camdepth::data
