#include "tools/camdepth/image_io.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "data/io.h"
#include "engine/error.h"

namespace camdepth::cli {
using data::write_image;

namespace {

cv::Mat to_u16(const cv::Mat& f, double scale, double offset = 0) {
  cv::Mat out;
  f.convertTo(out, CV_16U, scale, offset * scale);  // saturates to [0, 65535]
  return out;
}

}  // namespace

cv::Mat read_rgb(const std::string& path) { return data::read_rgb8(path); }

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
