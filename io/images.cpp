#include "io/images.h"

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "engine/error.h"

namespace camdepth::io {
namespace {

uint32_t big_endian(const std::string& b, size_t at, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | static_cast<unsigned char>(b[at + i]);
  return v;
}

cv::Size png_size(const std::string& b) {
  // Signature, then the IHDR chunk: length, "IHDR", width, height.
  if (b.size() < 24 || b.compare(12, 4, "IHDR") != 0) return {};
  return {static_cast<int>(std::min<uint32_t>(big_endian(b, 16, 4), INT32_MAX)),
          static_cast<int>(std::min<uint32_t>(big_endian(b, 20, 4), INT32_MAX))};
}

cv::Size jpeg_size(const std::string& b) {
  // Walk the marker segments to the first start-of-frame (SOF0..SOF15 but DHT, JPG, DAC).
  size_t at = 2;
  while (at + 9 < b.size()) {
    if (static_cast<unsigned char>(b[at]) != 0xFF) return {};
    const unsigned marker = static_cast<unsigned char>(b[at + 1]);
    if (marker == 0xFF) {
      ++at;
      continue;
    }
    const uint32_t length = big_endian(b, at + 2, 2);
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC)
      return {static_cast<int>(big_endian(b, at + 7, 2)),
              static_cast<int>(big_endian(b, at + 5, 2))};
    at += 2 + length;
  }
  return {};
}

}  // namespace

cv::Size declared_size(const std::string& b) {
  if (b.size() >= 8 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) return png_size(b);
  if (b.size() >= 3 && b.compare(0, 3, "\xFF\xD8\xFF") == 0) return jpeg_size(b);
  return {};
}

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
