#include "data/io.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "engine/error.h"
#include "io/images.h"

namespace camdepth::data {

cv::Mat valid_mask(const cv::Mat& depth) {
  cv::Mat m = (depth > 0) & (depth < std::numeric_limits<float>::infinity());
  return m;
}

cv::Mat read_rgb8(const std::string& path) { return io::read_rgb(path); }

cv::Mat read_depth(const std::string& path, double scale, double invalid) {
  const cv::Mat raw = cv::imread(path, cv::IMREAD_ANYDEPTH);
  if (raw.empty()) fail(ErrorKind::kIo, path + ": cannot read the depth image");
  if (raw.channels() != 1)
    fail(ErrorKind::kInvalidArgument, path + ": depth must have one channel");
  cv::Mat d;
  raw.convertTo(d, CV_32F);
  if (invalid >= 0) d.setTo(0, d == float(invalid));
  d *= scale;
  cv::patchNaNs(d, 0);
  d.setTo(0, d < 0);
  return d;
}

void write_image(const std::string& path, const cv::Mat& m) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, m);
  } catch (const cv::Exception& e) {
    fail(ErrorKind::kIo, path + ": " + e.what());
  }
  if (!ok) fail(ErrorKind::kIo, path + ": could not be written");
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(ErrorKind::kIo, path + ": cannot open");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json read_json(const std::string& path) {
  try {
    return nlohmann::json::parse(read_text(path));
  } catch (const nlohmann::json::exception& e) {
    fail(ErrorKind::kInvalidArgument, path + ": not valid JSON: " + e.what());
  }
}

void check_same_size(const Sample& s, const std::string& depth_path) {
  if (s.rgb.size() != s.depth.size())
    fail(ErrorKind::kInvalidArgument, depth_path + ": depth is " + std::to_string(s.depth.cols) +
                                          "x" + std::to_string(s.depth.rows) + ", image is " +
                                          std::to_string(s.rgb.cols) + "x" +
                                          std::to_string(s.rgb.rows));
}

std::string camera_label(const Sample& s) {
  std::ostringstream o;
  o << s.rgb.cols << "x" << s.rgb.rows << " f=" << std::lround(s.k.mean_focal());
  return o.str();
}

}  // namespace camdepth::data
