#include "train/trainer.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "data/augment.h"
#include "engine/error.h"
#include "train/skip_balance.h"
#include "train/teacher.h"
#include "train/torch_net.h"
#include "train/weight_average.h"

namespace camdepth::train {
namespace fs = std::filesystem;

namespace {

// The weight average of a run with TrainOptions::average_decay, beside its checkpoint.
constexpr const char* kAverageFile = "average.safetensors";

struct Batch {
  torch::Tensor rgb;    // uint8 [n, h, w, 3]
  torch::Tensor depth;  // float [n, 1, H, W], padded network size, 0 invalid
  std::vector<Intrinsics> k;
};

data::Sample draw(std::vector<DataSource>& sources, cv::Size size, const TrainOptions& o,
                  std::mt19937_64& rng) {
  DataSource& src = sources[std::uniform_int_distribution<size_t>(0, sources.size() - 1)(rng)];
  data::Sample s;
  if (src.render) {
    const data::Camera cam = data::sample_camera(src.cameras, size, rng);
    const uint64_t scene = std::uniform_int_distribution<uint64_t>(0, src.scenes - 1)(rng);
    const int view = std::uniform_int_distribution<int>(0, 1 << 20)(rng);
    s = data::render_sample(scene, view, cam, src.synth).sample;
    if (o.max_scale > 1 && std::uniform_real_distribution<double>(0, 1)(rng) < o.render_augment)
      s = data::random_crop(s, size, o.min_scale, o.max_scale, rng);
  } else {
    const size_t i = std::uniform_int_distribution<size_t>(0, src.dataset->size() - 1)(rng);
    s = data::random_crop(src.dataset->get(i), size, o.min_scale, o.max_scale, rng);
  }
  if (o.mirror && std::uniform_int_distribution<int>(0, 1)(rng)) s = data::mirror(s);
  if (o.colour_augment > 0 && std::uniform_real_distribution<double>(0, 1)(rng) < o.colour_augment)
    s = data::jitter_colour(s, data::random_colour_jitter(rng));
  return s;
}

int batch_size(const TrainOptions& o, cv::Size size) {
  if (o.batch_pixels <= 0) return o.batch;
  return int(std::max<int64_t>(1, o.batch_pixels / (int64_t(size.width) * size.height)));
}

Batch make_batch(std::vector<DataSource>& sources, cv::Size size, int multiple,
                 const TrainOptions& o, std::mt19937_64& rng) {
  const int H = (size.height + multiple - 1) / multiple * multiple;
  const int W = (size.width + multiple - 1) / multiple * multiple;
  const int n = batch_size(o, size);
  Batch b;
  b.rgb = torch::empty({n, size.height, size.width, 3}, torch::kUInt8);
  b.depth = torch::zeros({n, 1, H, W});
  for (int i = 0; i < n; ++i) {
    const data::Sample s = draw(sources, size, o, rng);
    std::memcpy(b.rgb[i].data_ptr<uint8_t>(), s.rgb.data, size_t(size.area()) * 3);
    const torch::Tensor d =
        torch::from_blob(s.depth.data, {size.height, size.width}, torch::kFloat32);
    b.depth[i][0].narrow(0, 0, size.height).narrow(1, 0, size.width).copy_(d);
    b.k.push_back(s.k);
  }
  return b;
}

struct StepBatch {
  cv::Size size;
  Batch batch;
};

// Everything random in a step derives from (seed, step): a resumed run sees the same data.
StepBatch draw_step(std::vector<DataSource>& sources, int step, int multiple,
                    const TrainOptions& o) {
  std::seed_seq seq{uint32_t(o.seed), uint32_t(step), 99u};
  std::mt19937_64 rng(seq);
  const cv::Size size = o.sizes[std::uniform_int_distribution<size_t>(0, o.sizes.size() - 1)(rng)];
  return {size, make_batch(sources, size, multiple, o, rng)};
}

double learning_rate(const TrainOptions& o, int step) {
  double f = 1;
  if (o.schedule == "cosine") f = 0.5 * (1 + std::cos(M_PI * step / std::max(1, o.steps)));
  if (o.schedule == "step") f = step < o.steps / 2 ? 1 : step < o.steps * 3 / 4 ? 0.5 : 0.25;
  if (o.warmup > 0 && step < o.warmup) f *= double(step + 1) / o.warmup;
  return o.lr * f;
}

// What a checkpoint records of how its run trains, so that it resumes only as it was started.
struct RunKind {
  bool frozen_encoder = false;
  double teacher_weight = 0;
};

// Writes a model file that names the step it was taken at, atomically.
void write_step_model(Model m, int step, const fs::path& path, const RunKind& kind = {}) {
  SafetensorsFile f;
  if (kind.frozen_encoder) f.metadata["frozen_encoder"] = "true";
  if (kind.teacher_weight > 0) f.metadata["teacher_weight"] = std::to_string(kind.teacher_weight);
  f.metadata["architecture"] = m.arch.to_json().dump();
  f.metadata["id"] = m.id;
  f.metadata["version"] = m.version;
  f.metadata["step"] = std::to_string(step);
  f.tensors = std::move(m.tensors);
  write_safetensors(path.string() + ".tmp", f);
  fs::rename(path.string() + ".tmp", path);
}

int step_of(const fs::path& model_file) {
  return std::stoi(read_safetensors(model_file.string()).metadata.at("step"));
}

// The optimizer's state holds one entry per trainable tensor, so a run resumes only with the
// tensors it was started with; and a teacher's weight changes what the run optimizes.
void check_same_run_kind(const std::map<std::string, std::string>& checkpoint_metadata,
                         const TrainOptions& o) {
  const bool was = checkpoint_metadata.count("frozen_encoder") > 0;
  if (was != o.freeze_encoder)
    fail(ErrorKind::kInvalidArgument,
         o.out_dir + (was ? " keeps its encoder fixed: resume it as it was started, with "
                            "--freeze-encoder"
                          : " trains its encoder: resume it as it was started, without "
                            "--freeze-encoder"));
  const auto teacher = checkpoint_metadata.find("teacher_weight");
  const std::string had = teacher == checkpoint_metadata.end() ? "" : teacher->second;
  const std::string asked = o.teacher_weight > 0 ? std::to_string(o.teacher_weight) : "";
  if (had != asked)
    fail(ErrorKind::kInvalidArgument,
         o.out_dir + (had.empty() ? " was started without a teacher: resume it without one"
                                  : " was started with a teacher of weight " + had +
                                        ": resume it with the same --teacher-weight"));
}

void write_checkpoint(const TorchNet& net, torch::optim::Adam& opt, const WeightAverage* average,
                      int step, const RunKind& kind, const fs::path& dir) {
  // The optimizer state first, under its step, and the weight average; then the weights, whose
  // metadata names that step. A run killed in between resumes from the previous, complete set.
  const fs::path opt_path = dir / ("optimizer-" + std::to_string(step) + ".pt");
  torch::save(opt, (opt_path.string() + ".tmp"));
  fs::rename(opt_path.string() + ".tmp", opt_path);
  if (average) write_step_model(net.to_model(average->weights()), step, dir / kAverageFile);
  write_step_model(net.to_model(), step, dir / "checkpoint.safetensors", kind);
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("optimizer-", 0) == 0 && e.path() != opt_path) fs::remove(e.path());
  }
}

void resume_average(WeightAverage& average, const fs::path& file, int step) {
  if (!fs::exists(file))
    fail(ErrorKind::kInvalidArgument, "this run has no weight average to resume (" + file.string() +
                                          "): resume it as it was started, without --average");
  if (step_of(file) != step)
    fail(ErrorKind::kInvalidModel,
         file.string() + " is not of the checkpoint's step " + std::to_string(step));
  std::map<std::string, torch::Tensor> saved;
  for (const auto& [name, t] : Model::load(file.string()).tensors) saved[name] = to_tensor(t);
  average.assign(saved);
}

// Rescales the skips on eight samples drawn as a step draws them (its own seed), at the first
// size rounded down to the network's multiple.
void balance_on_first_data(Model& m, std::vector<DataSource>& sources, const TrainOptions& o) {
  const int multiple = m.arch.size_multiple;
  const cv::Size size(std::max(multiple, o.sizes[0].width / multiple * multiple),
                      std::max(multiple, o.sizes[0].height / multiple * multiple));
  TrainOptions calibration = o;
  calibration.batch = 8;
  calibration.batch_pixels = 0;
  std::seed_seq seq{uint32_t(o.seed), 77u};
  std::mt19937_64 rng(seq);
  const Batch b = make_batch(sources, size, multiple, calibration, rng);
  const SkipBalance r = balance_skips(m, b.rgb, b.k, o.skip_std);
  if (o.quiet) return;
  std::cerr << "skip balance (level: std before -> scale):";
  for (size_t i = 0; i < r.scale.size(); ++i)
    std::cerr << " " << i + 1 << ": " << r.std_before[i] << " -> " << r.scale[i];
  std::cerr << "\n";
}

}  // namespace

// Validates the model file just written and logs it.
void log_validation(const fs::path& model_file, int steps_done,
                    const std::vector<ValidationSet>& sets, const TrainOptions& o,
                    std::ofstream& log) {
  const nlohmann::json v = validate(model_file.string(), sets, o.validation);
  log << nlohmann::json{{"step", steps_done}, {"validation", v}}.dump() << "\n" << std::flush;
  if (o.quiet) return;
  std::cerr << "\nvalidation after " << steps_done << " steps (abs.rel):";
  for (const auto& [name, m] : v.items())
    std::cerr << " " << name << " " << m.at("abs_rel").get<double>();
  std::cerr << "\n";
}

TrainResult train(const Model& initial, std::vector<DataSource>& sources, const TrainOptions& o,
                  const std::vector<ValidationSet>& validation, const Model* teacher) {
  if (sources.empty()) fail(ErrorKind::kInvalidArgument, "no training data");
  if (initial.arch.network != Network::kCamConvUNet)
    fail(ErrorKind::kInvalidArgument,
         "camdepth-train trains CAM-Conv U-Nets; '" + initial.arch.name +
             "' predicts depth only (use its encoder with --init-encoder instead)");
  if (o.loss.depth_loss == DepthLoss::kLog && !initial.arch.inverse_depth_softplus)
    fail(ErrorKind::kInvalidArgument, "--depth-loss log needs a positive inverse depth: '" +
                                          initial.arch.name +
                                          "' has no \"inverse_depth_activation\": \"softplus\"");
  if ((teacher != nullptr) != (o.teacher_weight > 0))
    fail(ErrorKind::kInvalidArgument, "a teacher and its weight (> 0) go together");
  if (teacher && teacher->arch.to_json() != initial.arch.to_json())
    fail(ErrorKind::kInvalidArgument, "the teacher's architecture is not the trained model's");
  if (o.batch <= 0 || o.steps <= 0)
    fail(ErrorKind::kInvalidArgument, "batch and steps must be > 0");
  if (o.until < 0 || o.until > o.steps)
    fail(ErrorKind::kInvalidArgument, "the step to end at must be within the run's steps");
  const int end = o.until > 0 ? o.until : o.steps;
  if (o.threads > 0) torch::set_num_threads(o.threads);
  torch::manual_seed(o.seed);
  const fs::path dir(o.out_dir);
  fs::create_directories(dir);
  const fs::path ckpt = dir / "checkpoint.safetensors";

  Model start = initial;
  int first_step = 0;
  if (o.resume && fs::exists(ckpt)) {
    start = Model::load(ckpt.string());
    const auto metadata = read_safetensors(ckpt.string()).metadata;
    first_step = std::stoi(metadata.at("step"));
    check_same_run_kind(metadata, o);
    // The run goes on with the network it was started with; another one asked for would
    // otherwise be ignored without a word.
    if (start.arch.to_json() != initial.arch.to_json())
      fail(ErrorKind::kInvalidArgument,
           o.out_dir + " was started with another architecture than '" + initial.arch.name +
               "' as given now: resume it with the architecture it was started with, or start "
               "a new run (--fresh)");
  }
  if (o.skip_std > 0 && first_step == 0) balance_on_first_data(start, sources, o);
  TorchNet net(start);
  net.freeze_batch_norm(o.freeze_bn);
  if (o.freeze_encoder) net.freeze_encoder();
  torch::optim::Adam opt(net.trainable(), torch::optim::AdamOptions(o.lr));
  std::unique_ptr<EncoderTeacher> distill;
  if (teacher) distill = std::make_unique<EncoderTeacher>(*teacher);
  const RunKind kind{o.freeze_encoder, o.teacher_weight};
  std::unique_ptr<WeightAverage> average;
  if (o.average_decay > 0)
    average = std::make_unique<WeightAverage>(net.tensors(), o.average_decay);
  if (first_step > 0) {
    torch::load(opt, (dir / ("optimizer-" + std::to_string(first_step) + ".pt")).string());
    if (average) resume_average(*average, dir / kAverageFile, first_step);
    if (!average && fs::exists(dir / kAverageFile))
      fail(ErrorKind::kInvalidArgument,
           o.out_dir + " averages its weights: resume it as it was started, with --average");
    if (!o.quiet) std::cerr << "resuming " << o.out_dir << " at step " << first_step << "\n";
  }
  if (first_step > end)
    fail(ErrorKind::kInvalidArgument, o.out_dir + " is at step " + std::to_string(first_step) +
                                          ", past the step to end at (" + std::to_string(end) +
                                          ")");

  std::ofstream log(dir / "log.jsonl", std::ios::app);
  std::map<std::tuple<int, int, int>, Graph> graphs;
  const int multiple = start.arch.size_multiple;
  std::vector<double> losses;
  const auto t0 = std::chrono::steady_clock::now();
  int images = 0;
  // The next step's batch is drawn (rendered) while this step trains: rendering fills the cores
  // libtorch leaves idle (with the two in turn the process used 1.4 of 2 cores).
  auto prefetch = [&](int step) {
    return std::async(std::launch::async,
                      [&, step] { return draw_step(sources, step, multiple, o); });
  };
  std::future<StepBatch> next = prefetch(first_step);
  for (int step = first_step; step < end; ++step) {
    const StepBatch drawn = next.get();
    if (step + 1 < end && step + 1 != o.stop_after) next = prefetch(step + 1);
    const Batch& b = drawn.batch;
    const cv::Size size = drawn.size;
    const int n = int(b.depth.size(0));
    const auto key = std::make_tuple(n, int(b.depth.size(2)), int(b.depth.size(3)));
    if (!graphs.count(key))
      graphs.emplace(key, build_graph(start.arch, n, std::get<1>(key), std::get<2>(key)));
    const Graph& g = graphs.at(key);

    const double lr = learning_rate(o, step);
    for (auto& group : opt.param_groups())
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    net.train(true);
    std::map<std::string, torch::Tensor> skips;
    const auto outputs = net.forward(g, b.rgb, b.k, distill ? &skips : nullptr);
    const LossTerms loss = compute_loss(g, outputs, b.depth, b.k, o.loss);
    torch::Tensor total = loss.total;
    double teacher_term = 0;
    if (distill) {
      const torch::Tensor t = distill->loss(g, b.rgb, b.k, skips);
      teacher_term = t.item<double>();
      total = total + o.teacher_weight * t;
    }
    opt.zero_grad();
    total.backward();
    opt.step();
    if (average) average->update(net.tensors(), step);
    images += n;

    const double value = total.item<double>();
    if (!std::isfinite(value))
      fail(ErrorKind::kInvalidArgument, "loss is not finite at step " + std::to_string(step));
    losses.push_back(value);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double ips = images / secs;
    if (step % o.log_every == 0 || step + 1 == end) {
      nlohmann::json line{{"step", step},
                          {"loss", value},
                          {"depth", loss.depth},
                          {"gradient", loss.gradient},
                          {"confidence", loss.confidence},
                          {"normals", loss.normals},
                          {"lr", lr},
                          {"images_per_second", ips},
                          {"width", size.width},
                          {"height", size.height},
                          {"batch", n}};
      if (distill) line["teacher"] = teacher_term;
      log << line.dump() << "\n" << std::flush;
      if (!o.quiet) {
        const double eta =
            (end - step - 1) * double(images) / (step + 1 - first_step) / std::max(ips, 1e-9);
        std::fprintf(stderr,
                     "\rstep %d/%d  loss %.4f  (d %.4f g %.4f c %.4f n %.4f)  lr %.2e  %.2f img/s  "
                     "ETA %.0f s   ",
                     step + 1, o.steps, value, loss.depth, loss.gradient, loss.confidence,
                     loss.normals, lr, ips, eta);
      }
    }
    if (step + 1 == o.stop_after) {
      TrainResult killed;
      killed.first_step = first_step;
      killed.last_step = step + 1;
      return killed;
    }
    const bool validate_now = !validation.empty() && o.validate_every > 0 &&
                              ((step + 1) % o.validate_every == 0 || step + 1 == end);
    if ((step + 1) % o.checkpoint_every == 0 || step + 1 == end || validate_now)
      write_checkpoint(net, opt, average.get(), step + 1, kind, dir);
    if (validate_now)
      log_validation(dir / (average ? kAverageFile : "checkpoint.safetensors"), step + 1,
                     validation, o, log);
  }
  if (!o.quiet) std::fprintf(stderr, "\n");

  TrainResult r;
  r.first_step = first_step;
  r.last_step = end;
  const size_t k = std::max<size_t>(1, losses.size() / 10);
  for (size_t i = 0; i < k && i < losses.size(); ++i) {
    r.first_loss += losses[i] / k;
    r.last_loss += losses[losses.size() - 1 - i] / k;
  }
  r.images_per_second =
      images /
      std::max(1e-9, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  Model out = average ? net.to_model(average->weights()) : net.to_model();
  out.version = "step-" + std::to_string(end);
  r.model_path = (dir / "model.safetensors").string();
  out.save(r.model_path);
  return r;
}

}  // namespace camdepth::train
