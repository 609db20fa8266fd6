#include "engine/device_params.h"

#include <CL/cl.h>

namespace camdepth {

std::string DeviceParams::build_options() const {
  std::string o = "-cl-std=CL1.2 -cl-mad-enable -DPIX=" + std::to_string(conv_pixels);
  if (!extra_options.empty()) o += " " + extra_options;
  return o;
}

DeviceParams device_params(unsigned long device_type, const std::string& vendor,
                           const std::string& name) {
  (void)vendor;
  (void)name;
  DeviceParams p;
  if (device_type & CL_DEVICE_TYPE_CPU) {
    // PoCL and other CPU drivers: 8 pixels x 32 channels fill 16 of the 32 AVX-512
    // registers; a work-group per output row gives every core whole rows to work on.
    p.row = "cpu";
    p.conv_pixels = 8;
    p.row_work_groups = true;
  } else if (device_type & CL_DEVICE_TYPE_GPU) {
    // GPUs have far more work-items than rows; fewer pixels per item keeps registers free
    // for occupancy and lets the driver pick work-group shapes.
    p.row = "gpu";
    p.conv_pixels = 4;
    p.row_work_groups = false;
  } else {
    p.row = "default";
  }
  return p;
}

}  // namespace camdepth
