#pragma once
// camdepth's own on-disk layout, written by `camdepth synth` and readable for user data:
//
//   DIR/rgb/NAME.png          8-bit RGB (any format OpenCV reads, any extension)
//   DIR/depth/NAME.png        16-bit z-depth, metres = value * depth_scale (0 = invalid),
//                             or DIR/depth/NAME.exr in metres
//   DIR/intrinsics/NAME.json  {"fx", "fy", "cx", "cy", "depth_scale"?, "camera"?}, or one
//   DIR/intrinsics.json       for every image of the folder
//   DIR/normals/NAME.exr, DIR/mask/NAME.png   optional (written by the renderer)
//
// depth_scale defaults to 0.001 (millimetres).
#include <string>

#include "data/sample.h"

namespace camdepth::data {

// name_prefix: only the samples whose names start with it (one sequence of a folder, such as
// `frag1_` of the SUN3D frames in ../shared/data/real), so that a split never mixes frames.
std::unique_ptr<Dataset> open_generic(const std::string& dir, const std::string& name_prefix = "");

struct WriteOptions {
  bool depth_png = true;   // 16-bit millimetres
  bool depth_exr = false;  // float metres
};

// Writes one sample (and, when not empty, its camera-frame normals and validity mask).
void write_generic(const std::string& dir, const Sample& s, const cv::Mat& normals,
                   const WriteOptions& options);

}  // namespace camdepth::data
