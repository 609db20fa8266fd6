#pragma once
// One RGB-D training or evaluation sample, whatever it came from (renderer or a data set).
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "engine/camera.h"

namespace camdepth::data {

struct Sample {
  cv::Mat rgb;         // CV_8UC3, RGB order
  cv::Mat depth;       // CV_32F metric z-depth in metres; 0 where invalid
  Intrinsics k;        // in pixels of this image
  std::string camera;  // groups samples by camera for per-camera metrics
  std::string name;    // unique within its data set
};

// A data set: random access to samples. Implementations are read-only and thread-safe.
class Dataset {
 public:
  virtual ~Dataset() = default;
  virtual size_t size() const = 0;
  virtual Sample get(size_t i) const = 0;
  virtual std::string description() const = 0;
};

// The z-depth validity mask of a sample (depth > 0 and finite), CV_8U 0/255.
cv::Mat valid_mask(const cv::Mat& depth);

// Opens a data set from a spec string, `KIND:PATH[?key=value&...]`:
//   generic:DIR         camdepth's own layout (what `camdepth synth` writes), see README
//   kitti:DIR           KITTI depth (annotated depth maps + raw images + calibration)
//   nyu:DIR             NYU Depth v2, extracted PNG/JPEG layout
//   tum:DIR             a TUM RGB-D sequence
//   2d3ds:DIR?views=N&f=F&size=WxH   2D-3D-S panoramas sampled to perspective views
// Throws Error(kInvalidArgument / kIo) with a message naming the problem.
std::unique_ptr<Dataset> open_dataset(const std::string& spec);

// "NAME=SPEC" as {NAME, SPEC}; a spec alone as {"", SPEC}. The name is what comes before the
// first '=' when no '?' does (a spec's own '=' are in its query); it may hold ':' and spaces.
std::pair<std::string, std::string> split_named_spec(const std::string& named);

// The options of a spec, "key=value&key=value" after its '?'; spec names it in errors.
std::map<std::string, std::string> parse_query(const std::string& query, const std::string& spec);

struct CameraDistribution;
// The camera options of a spec (sizes=, f=, hfov=, pp=) as a distribution.
CameraDistribution camera_options(const std::map<std::string, std::string>& options,
                                  const std::string& spec);

}  // namespace camdepth::data
