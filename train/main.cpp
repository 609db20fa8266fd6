// camdepth-train: trains a CAM-Conv U-Net on rendered and/or real RGB-D data and exports a
// model file the engine loads. Exit codes: 0 ok, 1 runtime failure, 2 usage or invalid input,
// 3 invalid model or weights file.
#include <fstream>
#include <iostream>

#include "data/sample.h"
#include "data/synth.h"
#include "engine/error.h"
#include "tools/camdepth/args.h"
#include "train/trainer.h"

namespace camdepth::train {
namespace {

const char* kUsage = R"(usage:
  camdepth-train (--arch ARCH.json | --init-model M.safetensors) --data SPEC [--data SPEC ...]
                 --out RUN_DIR [--steps N] [--batch N | --batch-pixels P] [--sizes WxH,...]
                 [--lr LR]
                 [--schedule constant|cosine|step] [--warmup N] [--checkpoint-every N]
                 [--seed S] [--threads N] [--init-encoder ENCODER.safetensors] [--freeze-bn]
                 [--loss-weights D,G,C,N] [--level-decay F] [--confidence-scale F]
                 [--scale-range MIN,MAX] [--render-augment P] [--no-mirror]
                 [--focal-normalization F|none]
                 [--no-camconv] [--fresh] [--skip-std S]
                 [--validate NAME=SPEC ...] [--validate-every N] [--validate-limit N]
                 [--validate-depth MIN,MAX]

SPEC is a data set (generic:DIR, kitti:DIR, nyu:DIR, tum:DIR, 2d3ds:DIR?...) or the renderer:
  render:?f=MIN,MAX | hfov=MIN,MAX [&pp=JITTER] [&scenes=N] [&spp=N] [&close=FRACTION]
Batches take one size of --sizes at a time; rendered samples use that size with the focal
lengths of their spec, read samples are rescaled and cropped to it. --batch-pixels P makes
each batch max(1, P / (W*H)) images of its size. --scale-range is the camera augmentation
(rescale by a factor in [MIN, MAX], crop); rendered samples get it with probability
--render-augment (0.5). --scale-range 1,1 trains on the exact cameras of the data.
--skip-std S (MobileNetV2 encoders, fresh runs): rescales the encoder's residual streams,
exactly, so that the skips the decoder reads have standard deviation S on the first data.
--validate NAME=SPEC (repeat it): every --validate-every steps (500) and at the end, the
checkpoint runs through the engine on each held-out SPEC (--validate-limit frames, all by
default; depth scored in --validate-depth, 0.2,10 m) and the log gets its abs.rel, sc.inv and
d1 under NAME. Never validate on data you train on.
)";

using cli::Args;
using cli::UsageError;

std::pair<double, double> pair_of(const Args& a, const std::string& key) {
  const std::string v = a.get(key);
  const size_t c = v.find(',');
  try {
    if (c == std::string::npos) throw std::invalid_argument("");
    return {std::stod(v.substr(0, c)), std::stod(v.substr(c + 1))};
  } catch (const std::exception&) {
    throw UsageError("--" + key + " takes A,B: " + v);
  }
}

DataSource source(const std::string& spec) {
  DataSource s;
  if (spec.rfind("render:", 0) == 0) {
    s.render = true;
    const size_t qm = spec.find('?');
    const auto q = data::parse_query(qm == std::string::npos ? "" : spec.substr(qm + 1), spec);
    s.cameras = data::camera_options(q, spec);
    if (q.count("scenes")) s.scenes = std::stoull(q.at("scenes"));
    s.synth = data::synth_options(q, spec);
    s.synth.render.threads = 1;  // training uses the cores
    if (s.scenes == 0) throw UsageError(spec + ": scenes must be > 0");
  } else {
    s.dataset = data::open_dataset(spec);
  }
  return s;
}

int run(int argc, char** argv) {
  const Args a(argc, argv, 1, {"freeze-bn", "no-mirror", "no-camconv", "fresh", "help"});
  if (a.flag("help")) {
    std::cout << kUsage;
    return 0;
  }
  a.only({"arch",
          "init-model",
          "data",
          "out",
          "steps",
          "batch",
          "sizes",
          "lr",
          "schedule",
          "warmup",
          "checkpoint-every",
          "batch-pixels",
          "render-augment",
          "seed",
          "threads",
          "init-encoder",
          "loss-weights",
          "level-decay",
          "confidence-scale",
          "scale-range",
          "focal-normalization",
          "skip-std",
          "validate",
          "validate-every",
          "validate-limit",
          "validate-depth"});
  if (!a.positional.empty()) throw UsageError("unexpected argument " + a.positional[0]);
  Model model;
  if (a.has("init-model")) {
    model = Model::load(a.get("init-model"));
  } else {
    std::ifstream in(a.need("arch"));
    if (!in) throw Error(ErrorKind::kIo, a.get("arch") + ": cannot open");
    Architecture arch;
    try {
      arch = Architecture::from_json(nlohmann::json::parse(in));
    } catch (const nlohmann::json::exception& e) {
      throw Error(ErrorKind::kInvalidModel, a.get("arch") + ": " + e.what());
    }
    if (a.flag("no-camconv")) arch.camconv = false;
    if (a.has("focal-normalization")) {
      const std::string f = a.get("focal-normalization");
      if (f == "none")
        arch.focal_normalization.reset();
      else
        arch.focal_normalization = float(a.number("focal-normalization"));
    }
    model = Model::random(arch, a.has("seed") ? uint64_t(a.integer("seed", 0, 1 << 30)) : 1);
    model.id = arch.name;
  }
  if (a.has("init-encoder")) load_encoder(model, a.get("init-encoder"));

  TrainOptions o;
  o.out_dir = a.need("out");
  if (a.has("steps")) o.steps = a.integer("steps", 1, 100000000);
  if (a.has("batch")) o.batch = a.integer("batch", 1, 1024);
  if (a.has("batch-pixels")) o.batch_pixels = a.integer("batch-pixels", 64, 1 << 30);
  if (a.has("render-augment")) o.render_augment = a.number("render-augment");
  if (!(o.render_augment >= 0 && o.render_augment <= 1))
    throw UsageError("--render-augment is a probability in [0, 1]");
  if (a.has("sizes")) o.sizes = data::parse_sizes(a.get("sizes"));
  if (a.has("lr")) o.lr = a.number("lr");
  if (!(o.lr > 0)) throw UsageError("--lr must be > 0");
  o.schedule = a.get("schedule", o.schedule);
  if (o.schedule != "constant" && o.schedule != "cosine" && o.schedule != "step")
    throw UsageError("--schedule is constant, cosine or step");
  if (a.has("warmup")) o.warmup = a.integer("warmup", 0, 100000000);
  if (a.has("checkpoint-every")) o.checkpoint_every = a.integer("checkpoint-every", 1, 100000000);
  if (a.has("seed")) o.seed = uint64_t(a.integer("seed", 0, 1 << 30));
  if (a.has("threads")) o.threads = a.integer("threads", 1, 256);
  if (a.has("loss-weights")) {
    const std::string v = a.get("loss-weights");
    if (std::sscanf(v.c_str(), "%lf,%lf,%lf,%lf", &o.loss.depth, &o.loss.gradient,
                    &o.loss.confidence, &o.loss.normals) != 4)
      throw UsageError("--loss-weights takes D,G,C,N");
  }
  if (a.has("level-decay")) o.loss.level_decay = a.number("level-decay");
  if (a.has("confidence-scale")) o.loss.confidence_scale = a.number("confidence-scale");
  if (a.has("scale-range")) std::tie(o.min_scale, o.max_scale) = pair_of(a, "scale-range");
  if (!(o.min_scale >= 1) || o.max_scale < o.min_scale)
    throw UsageError("--scale-range needs 1 <= MIN <= MAX");
  o.mirror = !a.flag("no-mirror");
  o.freeze_bn = a.flag("freeze-bn");
  if (a.has("skip-std")) {
    o.skip_std = a.number("skip-std");
    if (!(o.skip_std > 0)) throw UsageError("--skip-std must be > 0");
  }
  o.resume = !a.flag("fresh");

  std::vector<ValidationSet> validation;
  for (const std::string& named : a.all("validate")) {
    const auto [name, spec] = data::split_named_spec(named);
    if (name.empty()) throw UsageError("--validate takes NAME=SPEC: " + named);
    validation.push_back({name, data::open_dataset(spec)});
  }
  if (validation.empty() &&
      (a.has("validate-every") || a.has("validate-limit") || a.has("validate-depth")))
    throw UsageError("--validate-every, --validate-limit and --validate-depth need --validate");
  o.validate_every = a.has("validate-every") ? a.integer("validate-every", 1, 100000000) : 500;
  if (a.has("validate-limit")) o.validation.limit = size_t(a.integer("validate-limit", 1, 1 << 30));
  if (a.has("validate-depth")) {
    std::tie(o.validation.min_depth, o.validation.max_depth) = pair_of(a, "validate-depth");
    if (!(o.validation.min_depth > 0) || !(o.validation.max_depth > o.validation.min_depth))
      throw UsageError("--validate-depth needs 0 < MIN < MAX");
  }

  std::vector<DataSource> sources;
  for (const std::string& spec : a.all("data")) sources.push_back(source(spec));
  if (sources.empty()) throw UsageError("--data is required");
  const TrainResult r = train(model, sources, o, validation);
  std::cout << "trained steps " << r.first_step << ".." << r.last_step << ": loss " << r.first_loss
            << " -> " << r.last_loss << ", " << r.images_per_second << " images/s\nwrote "
            << r.model_path << "\n";
  return 0;
}

}  // namespace
}  // namespace camdepth::train

int main(int argc, char** argv) {
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  try {
    return camdepth::train::run(argc, argv);
  } catch (const camdepth::cli::UsageError& e) {
    std::cerr << "camdepth-train: " << e.what() << "\n" << camdepth::train::kUsage;
    return 2;
  } catch (const camdepth::Error& e) {
    std::cerr << "camdepth-train: " << e.what() << "\n";
    return camdepth::cli::exit_code(e.kind());
  } catch (const std::exception& e) {
    std::cerr << "camdepth-train: " << e.what() << "\n";
    return 1;
  }
}
