#pragma once
// Intrinsics from calibration files: a ROS camera_info YAML (ROS 1 camera_calibration files
// with camera_matrix, and CameraInfo messages with K or k) or an OpenCV calibration file
// (YAML, XML or JSON with camera_matrix or cameraMatrix, as cv::FileStorage writes it).
// The files are parsed by yaml-cpp (as ROS does), nlohmann-json and pugixml, not by
// cv::FileStorage: OpenCV 4.6's YAML parser loops for ever on some plain-text inputs
// (tests/fuzz/corpus/camera_info/regression-opencv-yaml-loop.yaml).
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

// The intrinsics for an image of width x height taken with camera c: as they are when c gives
// no size, the image's size is unknown (0) or it is c's; scaled when the image is c's resized
// (binning, a lower stream resolution; each axis by its own ratio, within 1% of each other).
// Any other size is a std::runtime_error: a crop moves the principal point by an amount the
// file cannot tell.
CameraIntrinsics intrinsics_for(const CalibratedCamera& c, int width, int height);

}  // namespace camdepth::cli
