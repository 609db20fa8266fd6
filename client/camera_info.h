#pragma once
// Intrinsics from calibration files: a ROS camera_info YAML (ROS 1 camera_calibration files
// with camera_matrix, and CameraInfo messages with K or k) or an OpenCV calibration file
// (YAML, XML or JSON with camera_matrix or cameraMatrix, as cv::FileStorage writes it).
// Those files centre pixel i at coordinate i; the intrinsics returned centre it at i + 0.5
// (cx and cy are 0.5 larger), camdepth's convention.
#include <stdexcept>
#include <string>

#include "client/client.h"

namespace camdepth::cli {

struct CalibratedCamera {
  CameraIntrinsics k;
  int width = 0, height = 0;  // 0 when the file does not say
};

// Throws std::runtime_error naming the file and what is missing.
CalibratedCamera read_camera_info(const std::string& path);

}  // namespace camdepth::cli
