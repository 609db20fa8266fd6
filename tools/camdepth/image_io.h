#pragma once
// Reading input images and writing the engine's maps as files.
#include <opencv2/core.hpp>
#include <string>

#include "engine/engine.h"

namespace camdepth::cli {

// Any image OpenCV decodes (8/16-bit, gray, RGB, RGBA), as 8-bit RGB. Throws kIo/kInvalidArgument.
cv::Mat read_rgb(const std::string& path);

enum class MapFormat { kExr, kPng };

// PNG scales, also in the README: inverse depth uint16 = 1/m * 1000; confidence uint16 =
// c * 65535; normals 16-bit RGB = (n + 1) / 2 * 65535.
constexpr double kInverseDepthPngScale = 1000.0;
constexpr double kConfidencePngScale = 65535.0;

// Writes inverse_depth, confidence, normals (.exr or .png) and preview.png into dir.
void write_prediction(const Prediction& p, const std::string& dir, MapFormat format);
cv::Mat depth_preview(const cv::Mat& inverse_depth);

}  // namespace camdepth::cli
