#include "data/render/sensor.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace camdepth::render {
namespace {

// cos^4-like fall-off, approximated by a quadratic in the squared normalized radius.
void apply_vignetting(cv::Mat& img, double strength) {
  const double cx = (img.cols - 1) / 2.0, cy = (img.rows - 1) / 2.0;
  const double r2max = cx * cx + cy * cy;
  for (int y = 0; y < img.rows; ++y) {
    cv::Vec3f* row = img.ptr<cv::Vec3f>(y);
    for (int x = 0; x < img.cols; ++x) {
      const double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / std::max(r2max, 1.0);
      row[x] *= float(1 - strength * r2);
    }
  }
}

}  // namespace

SensorEffects random_sensor(std::mt19937_64& rng) {
  auto u = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  SensorEffects e;
  e.exposure = std::exp(u(std::log(0.5), std::log(1.8)));
  e.white_balance = {u(0.88, 1.12), 1.0, u(0.88, 1.12)};
  e.gamma = u(1.8, 2.6);
  e.blur_sigma = u(0, 1) < 0.5 ? u(0.3, 1.2) : 0;
  e.read_noise = u(0, 0.02);
  e.shot_noise = u(0, 0.04);
  // Drawn after the older effects so that their values for a seed stay as they were.
  e.vignetting = u(0, 1) < 0.5 ? u(0.05, 0.4) : 0;
  e.jpeg_quality = u(0, 1) < 0.5 ? int(u(35, 95)) : 0;
  return e;
}

cv::Mat apply_sensor(const cv::Mat& radiance, const SensorEffects& e, std::mt19937_64& rng) {
  // Auto-exposure: the 90th percentile of luminance maps to 0.8 before the exposure error.
  cv::Mat lum;
  cv::cvtColor(radiance, lum, cv::COLOR_RGB2GRAY);
  std::vector<float> v(lum.begin<float>(), lum.end<float>());
  std::nth_element(v.begin(), v.begin() + v.size() * 9 / 10, v.end());
  const double p90 = std::max(1e-6, double(v[v.size() * 9 / 10]));
  cv::Mat img = radiance * (0.8 / p90 * e.exposure);
  std::vector<cv::Mat> ch;
  cv::split(img, ch);
  for (int c = 0; c < 3; ++c) ch[c] *= e.white_balance[c];
  cv::merge(ch, img);
  if (e.vignetting > 0) apply_vignetting(img, e.vignetting);
  if (e.blur_sigma > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), e.blur_sigma);
  cv::min(cv::max(img, 0.0), 1.0, img);
  cv::pow(img, 1.0 / e.gamma, img);
  std::normal_distribution<float> g(0.f, 1.f);
  for (auto it = img.begin<cv::Vec3f>(); it != img.end<cv::Vec3f>(); ++it)
    for (int c = 0; c < 3; ++c) {
      const float s = (*it)[c];
      const float read = g(rng), shot = g(rng);  // two statements' worth: a fixed order
      (*it)[c] = s + float(e.read_noise) * read + float(e.shot_noise * std::sqrt(s)) * shot;
    }
  cv::Mat out;
  img.convertTo(out, CV_8UC3, 255.0);
  if (e.jpeg_quality > 0) {
    // Compression artefacts as in most photographs; OpenCV's codec expects BGR.
    std::vector<uchar> bytes;
    cv::cvtColor(out, out, cv::COLOR_RGB2BGR);
    cv::imencode(".jpg", out, bytes, {cv::IMWRITE_JPEG_QUALITY, e.jpeg_quality});
    cv::cvtColor(cv::imdecode(bytes, cv::IMREAD_COLOR), out, cv::COLOR_BGR2RGB);
  }
  return out;
}

}  // namespace camdepth::render
