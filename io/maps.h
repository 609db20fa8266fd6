#pragma once
// The engine's maps as files: what each output is, its unit and PNG scale, and how it is
// encoded (EXR, PNG, PLY) and decoded back. One table used by the camdepth command, the daemon
// and the client library, so the three cannot disagree about a scale.
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/engine.h"

namespace camdepth::io {

enum class Output { kInverseDepth, kDepth, kConfidence, kNormals, kPoints, kPreview };
enum class MapFormat { kExr, kPng };

struct OutputInfo {
  Output output;
  const char* name;  // as in the API and the file names
  const char* unit;  // of the decoded values
  double png_scale;  // PNG value = value * png_scale (+ png_offset * png_scale)
  double png_offset;
};
const std::vector<OutputInfo>& output_table();
const OutputInfo& info(Output o);
std::optional<Output> parse_output(const std::string& name);
std::optional<MapFormat> parse_format(const std::string& name);
const char* format_name(MapFormat f);
// inverse_depth, confidence, normals: what is returned when nothing is asked for.
std::vector<Output> default_outputs();

struct EncodedOutput {
  Output output;
  std::string format;      // "exr", "png" or "ply"
  std::string media_type;  // image/x-exr, image/png, application/vnd.ply
  double scale = 1;        // PNG: stored = value * scale; otherwise 1
  int width = 0, height = 0;
  std::string bytes;
};

// image: the RGB input the prediction was made for (colours of the point cloud).
// preview is always an 8-bit colour PNG and points always a binary PLY, whatever the format.
EncodedOutput encode(const Prediction& p, const cv::Mat& image, Output o, MapFormat f);

// The decoded values of an encoded map, in the output's unit: CV_32F (inverse depth, depth,
// confidence), CV_32FC3 RGB = (x, y, z) (normals) or CV_8UC3 RGB (preview). Throws
// kInvalidArgument for bytes that do not decode. Not for points.
cv::Mat decode(Output o, const std::string& format, const std::string& bytes);

// Writes every requested output into dir as <name>.<format>.
void write_outputs(const Prediction& p, const cv::Mat& image, const std::vector<Output>& outputs,
                   MapFormat f, const std::string& dir);

cv::Mat depth_preview(const cv::Mat& inverse_depth);  // CV_8UC3 BGR, near is warm

}  // namespace camdepth::io
