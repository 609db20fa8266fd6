#include "io/outputs.h"

#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "engine/error.h"

namespace camdepth::io {
namespace {

// PNG scales, also in the README and proto/openapi.yaml: inverse depth in 0.001 1/m steps,
// depth in millimetres, confidence and normals over the full 16-bit range.
const std::vector<OutputInfo> kOutputs = {
    {Output::kInverseDepth, "inverse_depth", "1/m", 1000.0, 0},
    {Output::kDepth, "depth", "m", 1000.0, 0},
    {Output::kConfidence, "confidence", "1", 65535.0, 0},
    {Output::kNormals, "normals", "1", 65535.0 / 2, 1.0},
    {Output::kPoints, "points", "m", 1, 0},
    {Output::kPreview, "preview", "", 1, 0},
};

}  // namespace

const std::vector<OutputInfo>& output_table() { return kOutputs; }

const OutputInfo& info(Output o) {
  for (const OutputInfo& oi : kOutputs)
    if (oi.output == o) return oi;
  fail(ErrorKind::kInvalidArgument, "unknown output");
}

std::optional<Output> parse_output(const std::string& name) {
  for (const OutputInfo& oi : kOutputs)
    if (name == oi.name) return oi.output;
  return std::nullopt;
}

std::optional<MapFormat> parse_format(const std::string& name) {
  if (name == "exr") return MapFormat::kExr;
  if (name == "png") return MapFormat::kPng;
  return std::nullopt;
}

const char* format_name(MapFormat f) { return f == MapFormat::kExr ? "exr" : "png"; }

std::vector<Output> default_outputs() {
  return {Output::kInverseDepth, Output::kConfidence, Output::kNormals};
}

cv::Mat decode(Output o, const std::string& format, const std::string& bytes) {
  if (o == Output::kPoints) fail(ErrorKind::kInvalidArgument, "points are not an image");
  cv::Mat m;
  try {
    const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
    m = bytes.empty() ? cv::Mat() : cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    fail(ErrorKind::kInvalidArgument, std::string(info(o).name) + ": cannot decode: " + e.what());
  }
  if (m.empty()) fail(ErrorKind::kInvalidArgument, std::string(info(o).name) + ": not an image");
  if (o == Output::kPreview) {
    cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
    return m;
  }
  cv::Mat values;
  if (format == "png") {
    const OutputInfo& oi = info(o);
    m.convertTo(values, CV_32F, 1.0 / oi.png_scale, -oi.png_offset);
    if (o == Output::kDepth) values.setTo(std::numeric_limits<float>::infinity(), m == 0);
  } else {
    m.convertTo(values, CV_32F);
  }
  if (values.channels() == 3) cv::cvtColor(values, values, cv::COLOR_BGR2RGB);
  return values;
}

}  // namespace camdepth::io
