#pragma once
// A PNG writer for 16-bit maps that spends its time where asked: OpenCV's writer costs 6 ms
// for a 640x480 map and 18 ms for normals here whatever the compression level, most of it
// outside zlib. This one writes the rows unfiltered, as one zlib stream at `level` (0: stored,
// about 1 ms for normals).
#include <opencv2/core.hpp>
#include <string>

namespace camdepth::io {

// m: CV_16UC1 (grey) or CV_16UC3 (RGB, in that channel order). level: zlib 0-9.
std::string encode_png16(const cv::Mat& m, int level);

}  // namespace camdepth::io
