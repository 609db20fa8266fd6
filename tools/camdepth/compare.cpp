// camdepth compare: a predicted inverse-depth map against a reference known only up to a
// monotonic transform (a stereo disparity map with an unknown offset, a relative depth map).
// Spearman's rank correlation needs neither the scale nor the offset.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"
#include "tools/camdepth/commands.h"

namespace camdepth::cli {
namespace {

cv::Mat read_map(const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) fail(ErrorKind::kIo, path + ": cannot read as an image");
  if (m.channels() != 1) fail(ErrorKind::kInvalidArgument, path + ": expected a one-channel map");
  m.convertTo(m, CV_32F);
  return m;
}

// Average ranks, ties sharing the mean of their positions.
std::vector<double> ranks(const std::vector<float>& v) {
  std::vector<size_t> order(v.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    for (size_t k = i; k <= j; ++k) r[order[k]] = (i + j) / 2.0;
    i = j + 1;
  }
  return r;
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = double(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(std::max(saa * sbb, 1e-300));
}

int compare(const Args& a) {
  const cv::Mat pred = read_map(a.positional[0]);
  cv::Mat ref = read_map(a.need("reference"));
  if (ref.size() != pred.size())
    fail(ErrorKind::kInvalidArgument,
         "the reference is " + std::to_string(ref.cols) + "x" + std::to_string(ref.rows) +
             ", the prediction " + std::to_string(pred.cols) + "x" + std::to_string(pred.rows));
  std::vector<float> p, r;
  for (int y = 0; y < ref.rows; ++y)
    for (int x = 0; x < ref.cols; ++x) {
      const float v = ref.at<float>(y, x), q = pred.at<float>(y, x);
      if (v > 0 && std::isfinite(v) && std::isfinite(q)) {
        r.push_back(v);
        p.push_back(q);
      }
    }
  if (p.size() < 2) fail(ErrorKind::kInvalidArgument, "the reference has no valid pixels (> 0)");
  std::cout << "spearman " << pearson(ranks(p), ranks(r)) << " over " << p.size() << " pixels\n";
  return 0;
}

}  // namespace

Command compare_command() {
  return {"compare",
          "Spearman rank correlation of a predicted inverse-depth map with a reference",
          "",
          {{"INVERSE_DEPTH.exr", "the predicted inverse-depth map"}},
          {{"reference", "DISPARITY.png",
            "the reference map (disparity or inverse depth; 0 is "
            "invalid)",
            true}},
          compare};
}

}  // namespace camdepth::cli
