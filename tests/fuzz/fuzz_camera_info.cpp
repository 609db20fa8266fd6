// camdepth-client --camera-info: ROS camera_info YAML and OpenCV calibration files (YAML, XML,
// JSON). Any file gives intrinsics with positive focal lengths or a std::runtime_error.
#include <cmath>
#include <stdexcept>

#include "client/camera_info.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = camdepth::fuzz::as_file(data, size, ".yaml");
  try {
    const camdepth::cli::CalibratedCamera c = camdepth::cli::read_camera_info(path);
    if (!(c.k.fx > 0) || !(c.k.fy > 0)) camdepth::fuzz::unexpected("a focal length <= 0 passed");
  } catch (const std::runtime_error&) {
  }
  return 0;
}
