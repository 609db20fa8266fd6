#include "tools/camdepth/image_io.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"

namespace camdepth::cli {
namespace {

void write_image(const std::string& path, const cv::Mat& m) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, m);
  } catch (const cv::Exception& e) {
    fail(ErrorKind::kIo, path + ": " + e.what());
  }
  if (!ok) fail(ErrorKind::kIo, path + ": could not be written");
}

cv::Mat to_u16(const cv::Mat& f, double scale, double offset = 0) {
  cv::Mat out;
  f.convertTo(out, CV_16U, scale, offset * scale);  // saturates to [0, 65535]
  return out;
}

}  // namespace

cv::Mat read_rgb(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) fail(ErrorKind::kIo, path + ": no such file");
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    fail(ErrorKind::kInvalidArgument, path + ": cannot decode: " + e.what());
  }
  if (m.empty()) fail(ErrorKind::kInvalidArgument, path + ": not an image OpenCV can decode");
  if (m.depth() == CV_16U) {
    m.convertTo(m, CV_8U, 1.0 / 257.0);
  } else if (m.depth() == CV_32F) {
    m.convertTo(m, CV_8U, 255.0);
  } else if (m.depth() != CV_8U) {
    fail(ErrorKind::kInvalidArgument, path + ": unsupported pixel depth");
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
      fail(ErrorKind::kInvalidArgument, path + ": unsupported channel count");
  }
  return rgb;
}

cv::Mat depth_preview(const cv::Mat& inverse_depth) {
  // Robust range: 2nd to 98th percentile of inverse depth, near = warm.
  std::vector<float> v(inverse_depth.begin<float>(), inverse_depth.end<float>());
  std::sort(v.begin(), v.end());
  const float lo = v[v.size() * 2 / 100], hi = v[std::min(v.size() - 1, v.size() * 98 / 100)];
  cv::Mat u8;
  inverse_depth.convertTo(u8, CV_8U, 255.0 / std::max(hi - lo, 1e-6f),
                          -lo * 255.0 / std::max(hi - lo, 1e-6f));
  cv::Mat colour;
  cv::applyColorMap(u8, colour, cv::COLORMAP_TURBO);
  return colour;
}

void write_prediction(const Prediction& p, const std::string& dir, MapFormat format) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) fail(ErrorKind::kIo, dir + ": cannot create: " + ec.message());
  const std::filesystem::path d(dir);
  cv::Mat normals_bgr;
  cv::cvtColor(p.normals, normals_bgr, cv::COLOR_RGB2BGR);  // x in the red channel
  if (format == MapFormat::kExr) {
    write_image((d / "inverse_depth.exr").string(), p.inverse_depth);
    write_image((d / "confidence.exr").string(), p.confidence);
    write_image((d / "normals.exr").string(), normals_bgr);
  } else {
    write_image((d / "inverse_depth.png").string(), to_u16(p.inverse_depth, kInverseDepthPngScale));
    write_image((d / "confidence.png").string(), to_u16(p.confidence, kConfidencePngScale));
    write_image((d / "normals.png").string(), to_u16(normals_bgr, 65535.0 / 2, 1.0));
  }
  write_image((d / "preview.png").string(), depth_preview(p.inverse_depth));
}

}  // namespace camdepth::cli
