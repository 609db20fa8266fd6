#include "io/images.h"

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "engine/error.h"

namespace camdepth::io {

cv::Mat to_rgb8(const cv::Mat& decoded, const std::string& what) {
  cv::Mat m = decoded;
  if (m.depth() == CV_16U) {
    m.convertTo(m, CV_8U, 1.0 / 257.0);
  } else if (m.depth() == CV_32F) {
    m.convertTo(m, CV_8U, 255.0);
  } else if (m.depth() != CV_8U) {
    fail(ErrorKind::kInvalidArgument, what + ": unsupported pixel depth");
  }
  cv::Mat rgb;
  switch (m.channels()) {
    case 1:
      cv::cvtColor(m, rgb, cv::COLOR_GRAY2RGB);
      break;
    case 3:
      cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB);
      break;
    case 4:
      cv::cvtColor(m, rgb, cv::COLOR_BGRA2RGB);
      break;
    default:
      fail(ErrorKind::kInvalidArgument, what + ": unsupported channel count");
  }
  return rgb;
}

cv::Mat decode_rgb(const std::string& bytes, const std::string& what) {
  if (bytes.empty()) fail(ErrorKind::kInvalidArgument, what + ": empty");
  cv::Mat m;
  try {
    const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8U,
                      const_cast<char*>(bytes.data()));  // imdecode only reads it
    m = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    fail(ErrorKind::kInvalidArgument, what + ": cannot decode: " + e.what());
  }
  if (m.empty() || m.cols == 0 || m.rows == 0)
    fail(ErrorKind::kInvalidArgument, what + ": not an image OpenCV can decode");
  return to_rgb8(m, what);
}

cv::Mat read_rgb(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) fail(ErrorKind::kIo, path + ": no such file");
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  if (!in) fail(ErrorKind::kIo, path + ": cannot read");
  return decode_rgb(s.str(), path);
}

}  // namespace camdepth::io
