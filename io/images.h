#pragma once
// Input images from files or from memory, as the 8-bit RGB the engine takes. Shared by the
// commands, the daemon and the client library.
#include <opencv2/core.hpp>
#include <string>

#include "engine/camera.h"

namespace camdepth::io {

// Any image OpenCV decodes (PNG, JPEG, TIFF, EXR, ...; 8/16-bit or float; gray, RGB, RGBA) as
// CV_8UC3 RGB. An undecodable image is kInvalidArgument; `what` names it in messages.
cv::Mat decode_rgb(const std::string& bytes, const std::string& what = "image");
cv::Mat read_rgb(const std::string& path);  // a missing file is kIo

// The size a PNG or JPEG header declares, read without decoding; {0, 0} when the format is
// another or the header cannot be read (decoding then decides). Lets a server refuse an image
// whose declared size is over its limits before allocating it.
cv::Size declared_size(const std::string& bytes);

// decoded (as cv::imdecode/imread return it, BGR order) to CV_8UC3 RGB.
cv::Mat to_rgb8(const cv::Mat& decoded, const std::string& what);

}  // namespace camdepth::io
