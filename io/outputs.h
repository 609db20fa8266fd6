#pragma once
// What each output of camdepth is: its name, unit and PNG scale, and how its encoded bytes
// decode back to values. One table for the camdepth command, the daemon and the client
// library, so the three cannot disagree about a scale. OpenCV only: the client links it.
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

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

// The decoded values of an encoded map, in the output's unit: CV_32F (inverse depth, depth,
// confidence), CV_32FC3 RGB = (x, y, z) (normals) or CV_8UC3 RGB (preview). Throws
// Error(kInvalidArgument) for bytes that do not decode. Not for points.
cv::Mat decode(Output o, const std::string& format, const std::string& bytes);

}  // namespace camdepth::io
