#pragma once
// File helpers shared by the data set readers and writers.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

#include "data/sample.h"

namespace camdepth::data {

// Any image OpenCV decodes (8/16-bit or float, gray, RGB, RGBA) as CV_8UC3 RGB. A missing
// file is kIo, an undecodable one kInvalidArgument.
cv::Mat read_rgb8(const std::string& path);
// A depth image as CV_32F metres: value * scale; `invalid` raw values and 0 become 0.
cv::Mat read_depth(const std::string& path, double scale, double invalid = -1);
void write_image(const std::string& path, const cv::Mat& m);
nlohmann::json read_json(const std::string& path);
std::string read_text(const std::string& path);
void check_same_size(const Sample& s, const std::string& depth_path);
// "WxH fx=..": the default camera label.
std::string camera_label(const Sample& s);

}  // namespace camdepth::data
