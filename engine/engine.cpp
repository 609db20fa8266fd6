#include "engine/engine.h"

#include <algorithm>
#include <chrono>
#include <opencv2/imgproc.hpp>

#include "engine/device.h"
#include "engine/error.h"
#include "engine/executor.h"

namespace camdepth {

Engine::~Engine() = default;

std::unique_ptr<Engine> Engine::create(const std::string& model_path,
                                       const EngineOptions& options) {
  return create(Model::load(model_path), options);
}

std::unique_ptr<Engine> Engine::create(Model model, const EngineOptions& options) {
  std::unique_ptr<Engine> e(new Engine());
  e->model_ = std::move(model);
  e->options_ = options;
  const Architecture& a = e->model_.arch;
  WorkingResolution& r = e->options_.resolution;
  if (r.longest_side <= 0 && r.fixed_width <= 0) {
    // Networks trained at one fixed size (FastDepth: 224x224) keep it by default.
    r.fixed_width = a.default_width;
    r.fixed_height = a.default_height;
    if (r.fixed_width <= 0) r.longest_side = a.default_longest_side;
  }
  e->device_ = Device::open(options.device, options.cache_dir);
  if (options.faults) e->fault_generation_ = options.faults->on_create();
  const int m = e->model_.arch.size_multiple;
  const Graph nominal = build_graph(e->model_.arch, 1, m, m);
  try {
    e->weights_ =
        std::make_unique<PackedWeights>(pack_weights(*e->device_, nominal, e->model_.folded()));
  } catch (const cl::Error& err) {
    fail(ErrorKind::kDevice, std::string("uploading weights: ") + err.what());
  }
  e->info_ = {e->model_.id,
              e->model_.version,
              e->model_.arch.name,
              e->device_->info().name,
              e->device_->info().type_name,
              e->model_.parameter_count(),
              e->device_->build_seconds(),
              e->device_->built_from_cache()};
  e->model_.tensors.clear();  // the device holds the packed copy
  return e;
}

Geometry Engine::geometry_for(int width, int height, const Intrinsics& k) const {
  validate_image_size(width, height, options_.limits);
  validate_intrinsics(k, width, height, options_.limits);
  return plan_geometry(width, height, k, options_.resolution, model_.arch.size_multiple);
}

Executor& Engine::plan_for(int n, int h, int w) const {
  const auto key = std::make_tuple(n, h, w);
  for (size_t i = 0; i < plans_.size(); ++i)
    if (plans_[i].first == key) {
      std::rotate(plans_.begin(), plans_.begin() + i, plans_.begin() + i + 1);  // most recent first
      return *plans_.front().second;
    }
  // Plans run one at a time (the mutex), so plans of one input size share their activation
  // buffers: a smaller batch takes the buffers of the largest cached one, and a new largest
  // batch replaces the smaller ones, which are planned again from its buffers when needed.
  const Executor* largest = nullptr;
  int largest_n = 0;
  for (const auto& [k, ex] : plans_)
    if (std::get<1>(k) == h && std::get<2>(k) == w && std::get<0>(k) > largest_n) {
      largest = ex.get();
      largest_n = std::get<0>(k);
    }
  const Graph graph = build_graph(model_.arch, n, h, w);
  std::unique_ptr<Executor> ex;
  if (largest && largest_n > n) {
    ex = std::make_unique<Executor>(*device_, graph, *weights_, true, largest);
  } else {
    ex = std::make_unique<Executor>(*device_, graph, *weights_);
    plans_.erase(std::remove_if(plans_.begin(), plans_.end(),
                                [&](const auto& p) {
                                  return std::get<1>(p.first) == h && std::get<2>(p.first) == w;
                                }),
                 plans_.end());
  }
  if (static_cast<int>(plans_.size()) >= std::max(1, options_.max_cached_plans)) plans_.pop_back();
  plans_.insert(plans_.begin(), {key, std::move(ex)});
  return *plans_.front().second;
}

Prediction Engine::predict(const cv::Mat& image, const Intrinsics& k) const {
  return predict_batch({image}, {k}).front();
}

std::vector<Prediction> Engine::predict_batch(const std::vector<cv::Mat>& images,
                                              const std::vector<Intrinsics>& k) const {
  if (images.size() != k.size())
    fail(ErrorKind::kInvalidArgument, "predict_batch needs one intrinsics per image");
  if (images.empty()) return {};
  std::vector<Prediction> out(images.size());
  std::vector<Geometry> geoms;
  for (size_t i = 0; i < images.size(); ++i) {
    const cv::Mat& im = images[i];
    if (im.empty()) fail(ErrorKind::kInvalidArgument, "image " + std::to_string(i) + " is empty");
    if (im.type() != CV_8UC3)
      fail(ErrorKind::kInvalidArgument,
           "image " + std::to_string(i) + " must be 8-bit RGB (CV_8UC3)");
    geoms.push_back(geometry_for(im.cols, im.rows, k[i]));
  }
  std::vector<bool> done(images.size(), false);
  int runs = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    if (done[i]) continue;
    std::vector<const cv::Mat*> group_images;
    std::vector<Geometry> group_geoms;
    std::vector<Prediction*> group_out;
    for (size_t j = i; j < images.size(); ++j) {
      if (done[j] || geoms[j].valid_width != geoms[i].valid_width ||
          geoms[j].valid_height != geoms[i].valid_height)
        continue;
      done[j] = true;
      group_images.push_back(&images[j]);
      group_geoms.push_back(geoms[j]);
      group_out.push_back(&out[j]);
    }
    const auto start = std::chrono::steady_clock::now();
    run_group(group_images, group_geoms, group_out);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (Prediction* p : group_out) {
      p->batch_run = runs;
      p->batch_size = static_cast<int>(group_out.size());
      p->run_seconds = seconds;
    }
    ++runs;
  }
  return out;
}

void Engine::run_group(const std::vector<const cv::Mat*>& images,
                       const std::vector<Geometry>& geoms, std::vector<Prediction*>& out) const {
  const Geometry& g0 = geoms.front();
  const int n = static_cast<int>(images.size());
  const int vw = g0.valid_width, vh = g0.valid_height;
  // Resize on the host: area averaging when shrinking avoids aliasing the network sees.
  std::vector<uint8_t> rgb(size_t(n) * vw * vh * 3);
  std::vector<Intrinsics> ks;
  for (int i = 0; i < n; ++i) {
    cv::Mat dst(vh, vw, CV_8UC3, rgb.data() + size_t(i) * vw * vh * 3);
    const cv::Mat& src = *images[i];
    const bool shrink = vw < src.cols || vh < src.rows;
    if (src.cols == vw && src.rows == vh) {
      src.copyTo(dst);
    } else {
      cv::resize(src, dst, dst.size(), 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
    }
    ks.push_back(geoms[i].network_intrinsics);
  }

  std::lock_guard<std::mutex> lock(mutex_);
  try {
    if (options_.faults)
      if (const int code = options_.faults->on_run(fault_generation_))
        throw cl::Error(code, "injected fault");
    Executor& ex = plan_for(n, g0.padded_height, g0.padded_width);
    cl::Context& ctx = device_->context();
    cl::CommandQueue& q = device_->queue();
    cl::Buffer rgb_buf(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, rgb.size(), rgb.data());
    ex.enqueue(rgb_buf, vw, vh, ks);
    const Graph& graph = ex.graph();
    const DeviceTensor depth = ex.tensor(graph.depth_output);
    const DeviceTensor normals = ex.tensor(graph.normals_output);
    // Each map is sampled straight into its Prediction (CL_MEM_USE_HOST_PTR): no device copy on
    // a CPU device, the driver's own on a GPU. A request's maps then exist once in memory.
    std::vector<cl::Buffer> results;
    auto sample = [&](const DeviceTensor& src, int i, int c0, bool normals, cv::Mat& host) {
      const Geometry& g = geoms[i];
      const SampleScale s = output_sample_scale(g, src.w, src.h);
      const size_t bytes = host.total() * host.elemSize();
      results.emplace_back(ctx, CL_MEM_WRITE_ONLY | CL_MEM_USE_HOST_PTR, bytes, host.data);
      enqueue_sample_output(*device_, src, i, c0, normals ? 3 : 2, float(s.x), float(s.y), normals,
                            normals, results.back(), g.image_width, g.image_height);
      // Mapping is what makes the results visible at the host pointer on every device.
      void* mapped = q.enqueueMapBuffer(results.back(), CL_FALSE, CL_MAP_READ, 0, bytes);
      q.enqueueUnmapMemObject(results.back(), mapped);
    };
    for (int i = 0; i < n; ++i) {
      const int w = geoms[i].image_width, h = geoms[i].image_height;
      out[i]->geometry = geoms[i];
      // The kernel writes inverse depth and confidence as two planes of one block.
      cv::Mat planes(2 * h, w, CV_32F);
      out[i]->inverse_depth = planes.rowRange(0, h);
      out[i]->confidence = planes.rowRange(h, 2 * h);
      out[i]->normals.create(h, w, CV_32FC3);
      sample(depth, i, 0, false, planes);
      sample(normals, i, 2, true, out[i]->normals);
    }
    q.finish();  // the single wait of the whole run
  } catch (const cl::Error& err) {
    fail(ErrorKind::kDevice, std::string("OpenCL error while predicting: ") + err.what() + " (" +
                                 std::to_string(err.err()) + ")");
  }
}

}  // namespace camdepth
