// camdepth-train: trains a CAM-Conv U-Net on rendered and/or real RGB-D data and exports a
// model file the engine loads. Exit codes: 0 ok, 1 runtime failure, 2 usage or invalid input,
// 3 invalid model or weights file.
#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>

#include "cli/command_line.h"
#include "data/sample.h"
#include "data/synth.h"
#include "engine/error.h"
#include "train/trainer.h"

namespace camdepth::train {
namespace {

using cli::Args;
using cli::Command;
using cli::Option;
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

// On --init-model too: the input and output conventions hold no weight, so a trained network
// can be taught another camera or another way of reading pixels while keeping what it learnt.
void override_conventions(const Args& a, Architecture& arch) {
  if (a.has("focal-normalization")) {
    if (a.get("focal-normalization") == "none")
      arch.focal_normalization.reset();
    else if (const double f = a.number("focal-normalization"); f > 0)
      arch.focal_normalization = float(f);
    else
      throw UsageError("--focal-normalization is a focal length in px (> 0) or none");
  }
  if (a.has("input-colour")) {
    const std::string c = a.get("input-colour");
    if (c != "rgb" && c != "luma") throw UsageError("--input-colour is rgb or luma");
    arch.input_colour = c == "luma" ? InputColour::kLuma : InputColour::kRgb;
  }
  if (a.has("standardize-input")) {
    if (a.get("standardize-input") == "none") {
      arch.input_standardization.reset();
    } else {
      const auto [mean, spread] = pair_of(a, "standardize-input");
      if (!std::isfinite(mean) || !(spread > 0) || !std::isfinite(spread))
        throw UsageError("--standardize-input needs MEAN,STD with STD > 0, or none");
      arch.input_standardization = InputStandardization{float(mean), float(spread)};
    }
  }
}

int run(const Args& a) {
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
    model = Model::random(arch, a.has("seed") ? uint64_t(a.integer("seed", 0, 1 << 30)) : 1);
    model.id = arch.name;
  }
  override_conventions(a, model.arch);
  if (a.has("init-encoder")) load_encoder(model, a.get("init-encoder"));

  TrainOptions o;
  o.out_dir = a.need("out");
  if (a.has("steps")) o.steps = a.integer("steps", 1, 100000000);
  if (a.has("until")) o.until = a.integer("until", 1, o.steps);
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
  if (a.has("depth-loss")) {
    const std::string v = a.get("depth-loss");
    if (v == "inverse")
      o.loss.depth_loss = DepthLoss::kInverse;
    else if (v == "log")
      o.loss.depth_loss = DepthLoss::kLog;
    else
      throw UsageError("--depth-loss is inverse or log");
  }
  if (a.has("level-decay")) o.loss.level_decay = a.number("level-decay");
  if (a.has("confidence-scale")) o.loss.confidence_scale = a.number("confidence-scale");
  if (a.has("scale-range")) std::tie(o.min_scale, o.max_scale) = pair_of(a, "scale-range");
  if (!(o.min_scale >= 1) || o.max_scale < o.min_scale)
    throw UsageError("--scale-range needs 1 <= MIN <= MAX");
  o.mirror = !a.flag("no-mirror");
  if (a.has("colour-augment")) o.colour_augment = a.number("colour-augment");
  if (!(o.colour_augment >= 0 && o.colour_augment <= 1))
    throw UsageError("--colour-augment is a probability in [0, 1]");
  o.freeze_bn = a.flag("freeze-bn");
  o.freeze_encoder = a.flag("freeze-encoder");
  if (a.has("skip-std")) {
    o.skip_std = a.number("skip-std");
    if (!(o.skip_std > 0)) throw UsageError("--skip-std must be > 0");
  }
  if (a.has("average")) {
    o.average_decay = a.number("average");
    if (!(o.average_decay > 0 && o.average_decay < 1))
      throw UsageError("--average needs a decay in (0, 1), e.g. 0.999");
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
  std::optional<Model> teacher;
  if (a.has("teacher-encoder") != a.has("teacher-weight"))
    throw UsageError("--teacher-encoder and --teacher-weight go together");
  if (a.has("teacher-encoder")) {
    o.teacher_weight = a.number("teacher-weight");
    if (!(o.teacher_weight > 0) || !std::isfinite(o.teacher_weight))
      throw UsageError("--teacher-weight must be > 0");
    teacher = model;
    load_encoder(*teacher, a.get("teacher-encoder"));
  }
  const TrainResult r = train(model, sources, o, validation, teacher ? &*teacher : nullptr);
  std::cout << "trained steps " << r.first_step << ".." << r.last_step << ": loss " << r.first_loss
            << " -> " << r.last_loss << ", " << r.images_per_second << " images/s\nwrote "
            << r.model_path << "\n";
  return 0;
}

cli::Program train_program() {
  const std::vector<Option> options = {
      {"arch", "ARCH.json", "the architecture of a fresh model (or --init-model)"},
      {"init-model", "M.safetensors", "start from this model's weights (or --arch)"},
      {"data", "SPEC",
       "training data: a data set (generic:DIR, kitti:DIR, nyu:DIR, ...) or the "
       "renderer (render:?f=MIN,MAX|hfov=MIN,MAX[&pp=JITTER][&scenes=N][&spp=N][&close=F]"
       " [&furnished=F] [&tabletop=F] [&shelf=F] [&bins=F] [&groceries=F]); repeat it to mix",
       true, true},
      {"out", "RUN_DIR", "the run: checkpoints, log.jsonl and model.safetensors", true},
      {"steps", "N", "optimizer steps (1000)"},
      {"until", "STEP",
       "end after this step, checkpointed and exported; the learning rate still follows "
       "--steps, so that a later start (with other --data, say) resumes there as one run"},
      {"batch", "N", "images per batch (4)"},
      {"batch-pixels", "P", "instead of --batch: max(1, P / (W*H)) images of each batch's size"},
      {"sizes", "WxH,...",
       "training sizes, one per batch (256x192); rendered samples use the "
       "size with their spec's focal lengths, read ones are rescaled and cropped to it"},
      {"lr", "LR", "the learning rate (0.0001)"},
      {"schedule",
       "NAME",
       "the learning rate over the steps (cosine; step halves it at 50% and "
       "75%)",
       false,
       false,
       {"constant", "cosine", "step"}},
      {"warmup", "N", "linear warm-up steps (0)"},
      {"checkpoint-every", "N", "steps between checkpoints (100)"},
      {"seed", "S", "the seed of the weights and the data order (1)"},
      {"threads", "N", "libtorch threads (every core)"},
      {"init-encoder", "ENCODER.safetensors",
       "the encoder's weights from a pretrained file (FastDepth or MobileNetV2)"},
      {"teacher-encoder", "ENCODER.safetensors",
       "feature distillation: a fixed copy of the network with this pretrained encoder (FastDepth "
       "or MobileNetV2) runs on every batch, and the loss gains --teacher-weight times the "
       "squared error of the encoder's skips against the teacher's, relative to the teacher's"},
      {"teacher-weight", "W", "the weight of the --teacher-encoder term"},
      {"freeze-bn", "", "keep the batch-norm statistics fixed"},
      {"freeze-encoder", "",
       "keep the encoder's weights as they start (from --init-model or --init-encoder); train "
       "the decoder and the CAM-Convs only"},
      {"loss-weights", "D,G,C,N",
       "the weights of depth, gradient, confidence and normals (150,100,"
       "50,25, the paper's)"},
      {"depth-loss", "inverse|log",
       "the depth term: L1 on inverse depth (inverse, the paper's) or on its log, the "
       "relative error at every distance (log)"},
      {"level-decay", "F", "level i of the multi-scale loss is weighted F^i (0.6)"},
      {"confidence-scale", "F", "the confidence target is exp(-F |xi - xi_gt|) (1)"},
      {"scale-range", "MIN,MAX",
       "camera augmentation: rescale by a factor in [MIN, MAX], then "
       "crop (1,1.5); 1,1 trains on the exact cameras of the data"},
      {"render-augment", "P", "the probability that a rendered sample gets --scale-range (0.5)"},
      {"no-mirror", "", "no horizontal flips"},
      {"colour-augment", "P",
       "the probability that a sample's brightness, contrast and saturation are scaled by "
       "random factors in [0.6, 1.5], [0.6, 1.5] and [0.3, 1.8] (0)"},
      {"focal-normalization", "F|none",
       "the focal length f_n the network's output is relative "
       "to, on a fresh model or one from --init-model; none predicts metric inverse depth "
       "(the architecture's)"},
      {"input-colour",
       "NAME",
       "what the network reads of a pixel, on a fresh model or one from --init-model: RGB, or "
       "Rec. 601 luma in all three channels (the architecture's)",
       false,
       false,
       {"rgb", "luma"}},
      {"standardize-input", "MEAN,STD|none",
       "move each image's values (0-1) to this mean and standard deviation before the "
       "architecture's normalization; none reads them as they come (the architecture's)"},
      {"no-camconv", "", "the U-Net without CAM-Convs (the paper's ablation)"},
      {"fresh", "", "start over even where RUN_DIR has a checkpoint"},
      {"average", "DECAY",
       "keep an exponential moving average of the weights with this decay (e.g. 0.999); "
       "the average is validated and exported as model.safetensors"},
      {"skip-std", "S",
       "MobileNetV2 encoders, fresh runs: rescale the residual streams, exactly, "
       "so that the skips the decoder reads have standard deviation S on the first data"},
      {"validate", "NAME=SPEC",
       "a held-out data set scored through the engine every "
       "--validate-every steps and at the end, in the log under NAME; repeat it",
       false, true},
      {"validate-every", "N", "steps between validations (500)"},
      {"validate-limit", "N", "frames of each validation set (all)"},
      {"validate-depth", "MIN,MAX", "the depths validation scores, in metres (0.2,10)"}};
  return {Command{"camdepth-train",
                  "train a CAM-Conv U-Net on rendered and real RGB-D data",
                  "A killed run resumes from RUN_DIR's last checkpoint when started again with "
                  "the same RUN_DIR. Never validate on data you train on.",
                  {},
                  options,
                  run},
          "0  ok\n1  runtime failure\n2  usage or invalid input\n3  invalid model or weights "
          "file",
          1};
}

}  // namespace
}  // namespace camdepth::train

int main(int argc, char** argv) {
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  try {
    return camdepth::cli::run_program(camdepth::train::train_program(), argc, argv);
  } catch (const camdepth::Error& e) {
    std::cerr << "camdepth-train: " << e.what() << "\n";
    return camdepth::cli::exit_code(e.kind());
  } catch (const std::exception& e) {
    std::cerr << "camdepth-train: " << e.what() << "\n";
    return 1;
  }
}
