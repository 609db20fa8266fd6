#pragma once
// The engine's maps as files (EXR, PNG, PLY), by the table of io/outputs.h.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "engine/engine.h"
#include "io/outputs.h"

namespace camdepth::io {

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
// png_level: -1 writes 16-bit PNG maps through OpenCV (small files); 0-9 through io/png.h at
// that zlib level (0: stored, the fastest).
EncodedOutput encode(const Prediction& p, const cv::Mat& image, Output o, MapFormat f,
                     int png_level = -1);

// Writes every requested output into dir as <name>.<format>.
void write_outputs(const Prediction& p, const cv::Mat& image, const std::vector<Output>& outputs,
                   MapFormat f, const std::string& dir);

cv::Mat depth_preview(const cv::Mat& inverse_depth);  // CV_8UC3 BGR, near is warm

}  // namespace camdepth::io
