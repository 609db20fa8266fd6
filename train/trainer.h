#pragma once
// camdepth-train's loop: batches of one sensor size at a time from rendered and/or read data,
// Adam with a schedule, checkpoints that a killed run resumes from, a progress line and a
// JSON-lines log, and the exported model.
#include <memory>
#include <string>
#include <vector>

#include "data/sample.h"
#include "data/synth.h"
#include "engine/model.h"
#include "train/losses.h"
#include "train/validation.h"

namespace camdepth::train {

struct DataSource {
  std::unique_ptr<data::Dataset> dataset;  // read from disk (any reader), or
  bool render = false;                     // rendered on the fly with these cameras:
  data::CameraDistribution cameras;
  data::SynthOptions synth;
  uint64_t scenes = 1000;  // scene seeds drawn from [0, scenes)
};

struct TrainOptions {
  std::string out_dir;
  std::vector<cv::Size> sizes{{256, 192}};  // one per batch, drawn uniformly
  int batch = 4;
  // When > 0, the batch of each step holds max(1, batch_pixels / (w * h)) images of its size,
  // so that steps of large and small sizes cost about the same.
  int64_t batch_pixels = 0;
  int steps = 1000;
  // > 0: end after this step, checkpointed and exported, with the schedule still that of
  // `steps`, so that a later start resumes there (with other data, say) as one run.
  int until = 0;
  double lr = 1e-4;
  std::string schedule = "cosine";  // constant, cosine, step (x0.5 at 50% and 75%)
  int warmup = 0;                   // linear warm-up steps
  int checkpoint_every = 100;
  int log_every = 1;
  uint64_t seed = 1;
  double min_scale = 1.0, max_scale = 1.5;  // rescaling of read samples before cropping
  // Rendered samples get the same rescale-and-crop camera augmentation with this probability
  // (it scales f and moves the principal point, and adds the blur of upsampled photographs).
  double render_augment = 0.5;
  bool mirror = true;
  // The probability that a sample's brightness, contrast and saturation are scaled by random
  // factors (data::random_colour_jitter); 0 draws nothing, so the data of older runs stay.
  double colour_augment = 0;
  bool freeze_bn = false;
  // The encoder keeps the weights it starts with (a pretrained one its real-photograph features);
  // only the decoder and the CAM-Convs train.
  bool freeze_encoder = false;
  // > 0: a fresh run first rescales a MobileNetV2 encoder's skips to this standard deviation
  // (train/skip_balance.h).
  double skip_std = 0;
  // > 0: an exponential moving average of the weights with this decay (train/weight_average.h)
  // is kept, checkpointed, validated and exported instead of the last weights.
  double average_decay = 0;
  // > 0: with a teacher model given to train(), this weight times EncoderTeacher::loss joins
  // the loss (train/teacher.h).
  double teacher_weight = 0;
  int threads = 0;  // torch intra-op threads; 0: all cores
  LossWeights loss;
  bool resume = true;  // continue from out_dir/checkpoint.safetensors when present
  bool quiet = false;
  int stop_after = -1;  // tests: end after this step as if killed (no final checkpoint)
  // Every so many steps (and at the end) the checkpoint is validated on `validation` and a
  // {"step": steps done, "validation": {...}} line goes to the log; 0: never.
  int validate_every = 0;
  ValidationOptions validation;
};

struct TrainResult {
  int first_step = 0, last_step = 0;
  double first_loss = 0, last_loss = 0;  // means over the first and last 10% of steps run
  double images_per_second = 0;
  std::string model_path;
};

// Trains `initial` (random or pretrained weights) and writes out_dir/model.safetensors.
// teacher: initial's architecture with a teacher encoder's weights (o.teacher_weight > 0).
TrainResult train(const Model& initial, std::vector<DataSource>& sources, const TrainOptions& o,
                  const std::vector<ValidationSet>& validation = {},
                  const Model* teacher = nullptr);

}  // namespace camdepth::train
