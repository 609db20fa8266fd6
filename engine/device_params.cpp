#include "engine/device_params.h"

#include <CL/cl.h>

#include <cstdlib>
#include <string>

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
    // Winograd's transforms cost more than its saved multiplies below 64 input channels, and
    // below 64 outputs whatever the inputs (80 -> 32 ran at 0.75 and 80 -> 48 at 0.55 of the
    // direct kernel's speed); bands of 8 MiB are as fast as whole maps and cap the scratch
    // (bench: BM_Conv .../winograd:1).
    p.winograd_min_channels = 64;
    p.winograd_min_outputs = 64;
    p.winograd_band_kib = 8192;
  } else if (device_type & CL_DEVICE_TYPE_GPU) {
    // GPUs have far more work-items than rows; fewer pixels per item keeps registers free
    // for occupancy and lets the driver pick work-group shapes.
    p.row = "gpu";
    p.conv_pixels = 4;
    p.row_work_groups = false;
  } else {
    p.row = "default";
  }
  // For measuring the crossover and the tiling on a new device (bench/, docs/PERFORMANCE.md).
  if (const char* env = std::getenv("CAMDEPTH_CONV_PIXELS"); env && *env)
    p.conv_pixels = std::atoi(env);
  if (const char* env = std::getenv("CAMDEPTH_WINOGRAD_MIN_CHANNELS"); env && *env)
    p.winograd_min_channels = std::atoi(env);
  if (const char* env = std::getenv("CAMDEPTH_WINOGRAD_MIN_OUTPUTS"); env && *env)
    p.winograd_min_outputs = std::atoi(env);
  if (const char* env = std::getenv("CAMDEPTH_WINOGRAD_BAND_KIB"); env && *env)
    p.winograd_band_kib = std::atoi(env);
  return p;
}

}  // namespace camdepth
