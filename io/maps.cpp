#include "io/maps.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"
#include "io/png.h"

namespace camdepth::io {
namespace {

std::string encode_image(const cv::Mat& m, const char* ext) {
  std::vector<uchar> buf;
  // Uncompressed EXR: ZIP saves 6-8% on predicted maps and costs 13-20x the encoding time.
  std::vector<int> params;
  if (std::string(ext) == ".exr")
    params = {cv::IMWRITE_EXR_COMPRESSION, cv::IMWRITE_EXR_COMPRESSION_NO};
  if (!cv::imencode(ext, m, buf, params)) fail(ErrorKind::kIo, std::string("cannot encode ") + ext);
  return std::string(buf.begin(), buf.end());
}

cv::Mat depth_of(const cv::Mat& inverse_depth) {
  cv::Mat depth;
  cv::divide(1.0, inverse_depth, depth, CV_32F);  // 1/0 is +inf: no depth
  depth.setTo(std::numeric_limits<float>::infinity(), inverse_depth <= 0);
  return depth;
}

cv::Mat value_map(const Prediction& p, Output o) {
  switch (o) {
    case Output::kInverseDepth:
      return p.inverse_depth;
    case Output::kDepth:
      return depth_of(p.inverse_depth);
    case Output::kConfidence:
      return p.confidence;
    case Output::kNormals: {
      cv::Mat bgr;  // x in the red channel of the file
      cv::cvtColor(p.normals, bgr, cv::COLOR_RGB2BGR);
      return bgr;
    }
    default:
      fail(ErrorKind::kInvalidArgument, "not a map output");
  }
}

cv::Mat to_png16(const cv::Mat& values, const OutputInfo& oi) {
  cv::Mat v = values.clone();
  v.setTo(0, v != v);  // NaN
  if (oi.output == Output::kDepth)
    v.setTo(0, v == std::numeric_limits<float>::infinity());  // 0: no depth
  cv::Mat out;
  v.convertTo(out, CV_16U, oi.png_scale, oi.png_offset * oi.png_scale);  // saturates
  return out;
}

// Binary little-endian PLY: one vertex per pixel with a finite positive depth, camera frame
// (x right, y down, z forward), metres, with the pixel's colour.
std::string point_cloud(const Prediction& p, const cv::Mat& image) {
  const Intrinsics& k = p.geometry.image_intrinsics;
  std::string body;
  size_t count = 0;
  for (int y = 0; y < p.inverse_depth.rows; ++y)
    for (int x = 0; x < p.inverse_depth.cols; ++x) {
      const float inv = p.inverse_depth.at<float>(y, x);
      if (!(inv > 0) || !std::isfinite(inv)) continue;
      const float z = 1.0f / inv;
      const float xyz[3] = {static_cast<float>((x + 0.5 - k.cx) / k.fx * z),
                            static_cast<float>((y + 0.5 - k.cy) / k.fy * z), z};
      body.append(reinterpret_cast<const char*>(xyz), sizeof(xyz));
      const cv::Vec3b c = image.empty() ? cv::Vec3b(255, 255, 255) : image.at<cv::Vec3b>(y, x);
      body.append(reinterpret_cast<const char*>(&c[0]), 3);
      ++count;
    }
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment camdepth point cloud, camera frame, "
      "metres\nelement vertex " +
      std::to_string(count) +
      "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
      "property uchar green\nproperty uchar blue\nend_header\n";
  return header + body;
}

}  // namespace

cv::Mat depth_preview(const cv::Mat& inverse_depth) {
  // Robust range: 2nd to 98th percentile of the finite inverse depths, near = warm.
  std::vector<float> v;
  v.reserve(inverse_depth.total());
  for (auto it = inverse_depth.begin<float>(); it != inverse_depth.end<float>(); ++it)
    if (std::isfinite(*it)) v.push_back(*it);
  if (v.empty()) v.push_back(0);
  std::sort(v.begin(), v.end());
  const float lo = v[v.size() * 2 / 100], hi = v[std::min(v.size() - 1, v.size() * 98 / 100)];
  const double range = std::max(hi - lo, 1e-6f);
  cv::Mat u8;
  inverse_depth.convertTo(u8, CV_8U, 255.0 / range, -lo * 255.0 / range);
  cv::Mat colour;
  cv::applyColorMap(u8, colour, cv::COLORMAP_TURBO);
  return colour;
}

EncodedOutput encode(const Prediction& p, const cv::Mat& image, Output o, MapFormat f,
                     int png_level) {
  EncodedOutput e;
  e.output = o;
  e.width = p.inverse_depth.cols;
  e.height = p.inverse_depth.rows;
  if (o == Output::kPoints) {
    e.format = "ply";
    e.media_type = "application/vnd.ply";
    e.bytes = point_cloud(p, image);
  } else if (o == Output::kPreview) {
    e.format = "png";
    e.media_type = "image/png";
    e.bytes = encode_image(depth_preview(p.inverse_depth), ".png");
  } else if (f == MapFormat::kExr) {
    e.format = "exr";
    e.media_type = "image/x-exr";
    e.bytes = encode_image(value_map(p, o), ".exr");
  } else {
    e.format = "png";
    e.media_type = "image/png";
    e.scale = info(o).png_scale;
    if (png_level < 0)
      e.bytes = encode_image(to_png16(value_map(p, o), info(o)), ".png");
    else  // RGB normals as they are: this writer takes the channels in file order
      e.bytes = encode_png16(to_png16(o == Output::kNormals ? p.normals : value_map(p, o), info(o)),
                             png_level);
  }
  return e;
}

void write_outputs(const Prediction& p, const cv::Mat& image, const std::vector<Output>& outputs,
                   MapFormat f, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) fail(ErrorKind::kIo, dir + ": cannot create: " + ec.message());
  for (Output o : outputs) {
    const EncodedOutput e = encode(p, image, o, f);
    const std::string path =
        (std::filesystem::path(dir) / (std::string(info(o).name) + "." + e.format)).string();
    std::ofstream out(path, std::ios::binary);
    out.write(e.bytes.data(), static_cast<std::streamsize>(e.bytes.size()));
    if (!out) fail(ErrorKind::kIo, path + ": cannot write");
  }
}

}  // namespace camdepth::io
