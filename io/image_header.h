#pragma once
// What an image file says about itself before it is decoded. Apart from io/images so that the
// client, which links no engine, reads it too.
#include <opencv2/core.hpp>
#include <string>

namespace camdepth::io {

// The size a PNG or JPEG header declares, read without decoding; {0, 0} when the format is
// another or the header cannot be read (decoding then decides). Lets a server refuse an image
// whose declared size is over its limits before allocating it, and the client check that a
// calibration file is for the image it is sent with.
cv::Size declared_size(const std::string& bytes);

}  // namespace camdepth::io
