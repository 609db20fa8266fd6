#pragma once
// The usual single-view depth metrics (Eigen et al. 2014; l1.inv as in DeMoN and the
// CAM-Convs paper), computed per image over the valid pixels and averaged over images.
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

namespace camdepth::eval {

struct Metrics {
  double abs_rel = 0, sq_rel = 0, rmse = 0, rmse_log = 0, sc_inv = 0, l1_inv = 0;
  double d1 = 0, d2 = 0, d3 = 0;  // fraction with max(p/g, g/p) < 1.25, 1.25^2, 1.25^3
  size_t images = 0;
  double pixels = 0;
};

struct Protocol {
  double min_depth = 1e-3, max_depth = 80;
  enum class Crop { kNone, kEigen, kGarg } crop = Crop::kNone;
};
// "nyu": 1e-3..10 m, Eigen crop; "kitti": 1e-3..80 m, Garg crop; "none": everything valid.
Protocol preset(const std::string& name);

// Metrics of one image: pred and gt are CV_32F metric depth of the same size; gt <= 0 invalid.
// Returns false (and leaves m alone) when no pixel is valid.
bool image_metrics(const cv::Mat& pred, const cv::Mat& gt, const Protocol& p, Metrics& m);

class Accumulator {
 public:
  void add(const std::string& group, const Metrics& image);
  Metrics overall() const;
  const std::map<std::string, Metrics>& groups() const { return sums_; }
  static Metrics mean(const Metrics& sum);

 private:
  std::map<std::string, Metrics> sums_;
  Metrics total_;
};

nlohmann::json to_json(const Metrics& m);
// predictor: appended to each row's camera ("— median oracle"), when not empty.
std::string markdown_table(const Accumulator& a, const std::string& predictor = "");
// Metric depth from a network's inverse depth, clamped where it is not positive.
cv::Mat depth_from_inverse(const cv::Mat& inverse_depth);
// The median of the ground truth's valid depths (range and crop of p); 0 when none is valid.
double median_valid_depth(const cv::Mat& gt, const Protocol& p);

}  // namespace camdepth::eval
