#pragma once
// Input images from files or from memory, as the 8-bit RGB the engine takes. Shared by the
// commands, the daemon and the client library.
#include <opencv2/core.hpp>
#include <string>

#include "engine/camera.h"
#include "io/image_header.h"

namespace camdepth::io {

// Any image OpenCV decodes (PNG, JPEG, TIFF, EXR, ...; 8/16-bit or float; gray, RGB, RGBA) as
// CV_8UC3 RGB. An undecodable image is kInvalidArgument; `what` names it in messages.
cv::Mat decode_rgb(const std::string& bytes, const std::string& what = "image");
cv::Mat read_rgb(const std::string& path);  // a missing file is kIo

// decoded (as cv::imdecode/imread return it, BGR order) to CV_8UC3 RGB.
cv::Mat to_rgb8(const cv::Mat& decoded, const std::string& what);

}  // namespace camdepth::io
