#pragma once
// camdepth::Engine: the CAM-Conv U-Net of a model file, on one OpenCL device.
//
// Thread-safety: an Engine is immutable after create() returns. predict() and
// predict_batch() may be called from any number of threads at once; calls are serialized on
// the device's single in-order queue (one network in flight per engine), so concurrent callers
// wait for each other rather than interleave. For parallelism across devices, create one
// Engine per device.
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "engine/faults.h"
#include "engine/model.h"

namespace camdepth {

class Device;
class Executor;
struct PackedConv;

struct EngineOptions {
  std::string device;     // see Device::open: "" = best device, an index, or a name substring
  std::string cache_dir;  // kernel binary cache; "" = the default location (see device.h)
  WorkingResolution resolution;  // unset: the model's default size or longest side
  Limits limits;
  int max_cached_plans = 4;           // input shapes whose buffers stay allocated
  std::shared_ptr<FaultPlan> faults;  // tests only: failures to inject (engine/faults.h)
};

struct Prediction {
  cv::Mat inverse_depth;  // CV_32F, 1/m, the input image's size and pixel grid
  cv::Mat confidence;     // CV_32F in [0, 1]
  cv::Mat normals;        // CV_32FC3 unit vectors (x right, y down, z forward), camera frame
  Geometry geometry;      // how the image was fed to the network, intrinsics as used included
  // How it ran. predict_batch runs the images of one valid network size as one pass; these say
  // which pass of the call (0-based), how many images shared it, and its seconds.
  int batch_run = 0;
  int batch_size = 1;
  double run_seconds = 0;
};

struct EngineInfo {
  std::string model_id, model_version, architecture_name, device_name, device_type;
  int64_t parameters = 0;
  double kernel_build_seconds = 0;
  bool kernels_from_cache = false;
};

class Engine {
 public:
  static std::unique_ptr<Engine> create(const std::string& model_path,
                                        const EngineOptions& options = {});
  static std::unique_ptr<Engine> create(Model model, const EngineOptions& options = {});
  ~Engine();

  // image: CV_8UC3 in RGB order. Throws Error(kInvalidArgument) for a bad image or intrinsics.
  Prediction predict(const cv::Mat& image, const Intrinsics& k) const;
  // Several images, each with its own intrinsics (and size). Images that land on the same
  // network input size run as one batch.
  std::vector<Prediction> predict_batch(const std::vector<cv::Mat>& images,
                                        const std::vector<Intrinsics>& k) const;

  const Architecture& architecture() const { return model_.arch; }
  const WorkingResolution& resolution() const { return options_.resolution; }
  const EngineInfo& info() const { return info_; }
  Geometry geometry_for(int width, int height, const Intrinsics& k) const;

 private:
  Engine() = default;
  Executor& plan_for(int n, int h, int w) const;
  void run_group(const std::vector<const cv::Mat*>& images, const std::vector<Geometry>& geoms,
                 std::vector<Prediction*>& out) const;

  Model model_;
  EngineOptions options_;
  EngineInfo info_;
  int fault_generation_ = 0;  // this engine's number in options_.faults
  std::unique_ptr<Device> device_;
  std::unique_ptr<std::map<std::string, PackedConv>> weights_;
  mutable std::mutex mutex_;  // guards the plans and the device queue
  mutable std::vector<std::pair<std::tuple<int, int, int>, std::unique_ptr<Executor>>> plans_;
};

}  // namespace camdepth
