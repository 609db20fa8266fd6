#pragma once
// OpenCL devices: listing, choosing, and building camdepth's kernels once per device with a
// binary cache on disk.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/device_params.h"
#include "engine/opencl.h"

namespace camdepth {

struct DeviceInfo {
  int index = 0;  // position in list_devices()
  std::string name, vendor, driver_version, platform, platform_version;
  unsigned long type = 0;
  std::string type_name;  // gpu, accelerator, cpu, other
  uint64_t global_memory = 0;
  int compute_units = 0;
};

// Every device of every platform. Throws kDevice, saying what to install, if there is none.
std::vector<DeviceInfo> list_devices();

// Where compiled kernels are cached: `configured` if set, else $CAMDEPTH_CACHE_DIR, else
// $XDG_CACHE_HOME/camdepth/kernels, else ~/.cache/camdepth/kernels; empty if none applies.
std::string kernel_cache_dir(const std::string& configured);

class Device {
 public:
  // selector: "" picks a GPU, then an accelerator, then a CPU; a number picks that index of
  // list_devices(); anything else picks the first device whose name contains it.
  static std::unique_ptr<Device> open(const std::string& selector, const std::string& cache_dir);

  const DeviceInfo& info() const { return info_; }
  const DeviceParams& params() const { return params_; }
  cl::Context& context() { return context_; }
  cl::CommandQueue& queue() { return queue_; }
  cl::Kernel& kernel(const std::string& name);
  // Enqueues on the queue with the work-group shape this device wants.
  void launch(cl::Kernel& k, const cl::NDRange& global);
  double build_seconds() const { return build_seconds_; }
  bool built_from_cache() const { return from_cache_; }

 private:
  Device() = default;
  void build_programs(const std::string& cache_dir);

  DeviceInfo info_;
  DeviceParams params_;
  cl::Device device_;
  cl::Context context_;
  cl::CommandQueue queue_;
  std::vector<cl::Program> programs_;
  std::map<std::string, cl::Kernel> kernels_;
  double build_seconds_ = 0;
  bool from_cache_ = true;
};

}  // namespace camdepth
