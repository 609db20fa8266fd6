#pragma once
// Per-device tunables, CLBlast style: each is a -D define or a launch choice, with a default
// row and rows for device kinds that want different tiling.
#include <string>

namespace camdepth {

struct DeviceParams {
  std::string row;              // which row of the table matched
  int conv_pixels = 8;          // -DPIX: output pixels per work-item in the direct convolution
  bool row_work_groups = true;  // one output row per work-group (else the driver chooses)
  // 3x3 stride-1 convolutions with at least this many (physical) input channels and at least
  // winograd_min_outputs output channels run as Winograd F(2x2, 3x3); 0: never.
  int winograd_min_channels = 64;
  int winograd_min_outputs = 64;
  // Winograd runs in bands of tile rows whose transformed tensors take at most this many KiB,
  // so that they stay in the cache between its three kernels; 0: the whole map at once.
  int winograd_band_kib = 0;
  std::string extra_options;  // appended to the build options

  std::string build_options() const;
};

// device_type: CL_DEVICE_TYPE_* bits; names as the driver reports them.
DeviceParams device_params(unsigned long device_type, const std::string& vendor,
                           const std::string& name);

}  // namespace camdepth
