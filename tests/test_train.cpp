// The trainer: libtorch and the OpenCL engine agree on the same weights (small and
// ResNet-50), the losses behave, training lowers the loss, a killed run resumes exactly (its
// weight average too), and torchvision encoder weights load.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "data/synth.h"
#include "engine/error.h"
#include "engine/executor.h"
#include "engine/reference_ops.h"
#include "tests/testutil.h"
#include "train/losses.h"
#include "train/skip_balance.h"
#include "train/teacher.h"
#include "train/torch_net.h"
#include "train/trainer.h"
#include "train/weight_average.h"

namespace camdepth::test {
namespace {

namespace fs = std::filesystem;

Architecture load_arch(const std::string& name) {
  std::ifstream in(std::string(CAMDEPTH_SOURCE_DIR) + "/models/arch/" + name + ".json");
  return Architecture::from_json(nlohmann::json::parse(in));
}

std::vector<float> values(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().contiguous();
  return {c.data_ptr<float>(), c.data_ptr<float>() + c.numel()};
}

float max_abs(const std::vector<float>& v) {
  float m = 0;
  for (float x : v) m = std::max(m, std::abs(x));
  return m;
}

// The engine's outputs and libtorch's for one model and input, compared at 1e-4 of scale.
void expect_parity(const Model& model, int n, int h, int w, const std::string& what) {
  torch::manual_seed(3);
  const int vw = w - 5, vh = h - 3;
  const torch::Tensor rgb = torch::randint(0, 256, {n, vh, vw, 3}).to(torch::kUInt8);
  std::vector<Intrinsics> k;
  for (int i = 0; i < n; ++i) k.push_back({50.0 + 30 * i, 55.0 + 20 * i, vw * 0.45 + i, vh * 0.55});
  const Graph g = build_graph(model.arch, n, h, w);

  train::TorchNet net(model);
  net.train(false);
  torch::NoGradGuard no_grad;
  const auto outs = net.forward(g, rgb, k);

  const PackedWeights packed = pack_weights(device(), g, model.folded());
  Executor ex(device(), g, packed);
  cl::Buffer drgb(device().context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, size_t(rgb.numel()),
                  rgb.data_ptr<uint8_t>());
  ex.enqueue(drgb, vw, vh, k);
  device().queue().finish();
  const ref::Tensor depth = download(ex.tensor(g.depth_output), 2);
  const ref::Tensor normals = download(ex.tensor(g.normals_output), 5);
  const std::vector<float> xi_t = values(outs[g.depth_output].narrow(1, 0, 1));
  std::vector<float> xi_e, conf_e, n_e;
  for (int i = 0; i < n; ++i)
    for (int y = 0; y < depth.h; ++y)
      for (int x = 0; x < depth.w; ++x) xi_e.push_back(depth.at(i, 0, y, x));
  for (int i = 0; i < n; ++i)
    for (int y = 0; y < depth.h; ++y)
      for (int x = 0; x < depth.w; ++x) conf_e.push_back(depth.at(i, 1, y, x));
  for (int i = 0; i < n; ++i)
    for (int c = 2; c < 5; ++c)
      for (int y = 0; y < normals.h; ++y)
        for (int x = 0; x < normals.w; ++x) n_e.push_back(normals.at(i, c, y, x));
  // The input on its own, against the reference: a random network's outputs hardly move with
  // their input's offset. (The engine's is overwritten by then; test_ops compares it.)
  ref::Tensor image(n, 3, h, w);
  ref::input_convert(rgb.data_ptr<uint8_t>(), vw, vh, model.arch, whole(image));
  expect_close(values(outs[g.image]), image.data, 1e-5f, 1e-5f, what + " input");
  ASSERT_GT(max_abs(xi_t), 1e-3f);
  expect_close(xi_e, xi_t, 1e-4f * max_abs(xi_t), 1e-4f, what + " inverse depth");
  expect_close(conf_e, values(outs[g.depth_output].narrow(1, 1, 1)), 1e-4f, 1e-4f,
               what + " confidence");
  expect_close(n_e, values(outs[g.normals_output].narrow(1, 2, 3)), 2e-4f, 1e-4f,
               what + " normals");
}

TEST(Parity, SmallArchitectureTorchMatchesEngine) {
  expect_parity(Model::random(load_arch("small"), 4), 2, 64, 96, "small");
}

TEST(Parity, FastDepthEncoderUNetTorchMatchesEngine) {
  expect_parity(Model::random(load_arch("fastdepth-unet"), 4), 2, 64, 96, "fastdepth-unet");
}

// Both of the input's other readings at once: luma, standardized per image (two images, so that
// each gets its own statistics).
TEST(Parity, LumaStandardizedInputTorchMatchesEngine) {
  Architecture arch = load_arch("fastdepth-unet");
  arch.input_colour = InputColour::kLuma;
  arch.input_standardization = InputStandardization{0.46f, 0.225f};
  expect_parity(Model::random(arch, 4), 2, 64, 96, "fastdepth-unet, luma standardized");
}

TEST(Parity, MobileNetV2EncoderUNetTorchMatchesEngine) {
  expect_parity(Model::random(load_arch("mobilenetv2-unet"), 4), 1, 64, 96, "mobilenetv2-unet");
}

TEST(Parity, FastDepthTorchMatchesEngine) {
  expect_parity(Model::random(load_arch("fastdepth"), 4), 1, 64, 96, "fastdepth");
}

TEST(Parity, ResNet50TorchMatchesEngine) {
  expect_parity(Model::random(load_arch("resnet50"), 4), 1, 64, 64, "resnet50");
}

// The output of the node `name`: the channels of its own segment.
torch::Tensor node_output(const Graph& g, const std::vector<torch::Tensor>& outs,
                          const std::string& name) {
  for (const Node& nd : g.nodes)
    if (nd.name == name) {
      const Segment& seg =
          g.tensors[size_t(nd.output.tensor)].segments[size_t(std::max(0, nd.output.segment))];
      return outs[size_t(nd.output.tensor)].narrow(1, seg.logical_offset, seg.channels);
    }
  ADD_FAILURE() << "no node " << name;
  return {};
}

TEST(SkipBalance, RescalesTheSkipsAndKeepsTheEncoderFunction) {
  const Model before = Model::random(load_arch("mobilenetv2-unet"), 8);
  torch::manual_seed(5);
  const torch::Tensor rgb = torch::randint(0, 256, {2, 64, 96, 3}).to(torch::kUInt8);
  const std::vector<Intrinsics> k(2, Intrinsics{80, 80, 48, 32});
  Model after = before;
  const train::SkipBalance r = train::balance_skips(after, rgb, k, 1.0);
  ASSERT_EQ(r.scale.size(), 5u) << "five skip levels";
  EXPECT_EQ(r.scale.back(), 1.0) << "the head (ReLU6) is left alone";

  const Graph g = build_graph(before.arch, 2, 64, 96);
  torch::NoGradGuard no_grad;
  train::TorchNet a(before), b(after);
  const auto oa = a.forward(g, rgb, k), ob = b.forward(g, rgb, k);
  // The streams tapped as skips: blocks 1, 3, 6 and 13 (widths 16, 24, 32, 96).
  const std::vector<std::string> taps{"encoder.features.1.project", "encoder.features.3.project",
                                      "encoder.features.6.project", "encoder.features.13.project"};
  for (size_t i = 0; i < taps.size(); ++i) {
    const torch::Tensor ta = node_output(g, oa, taps[i]), tb = node_output(g, ob, taps[i]);
    EXPECT_NEAR(ta.std().item<double>(), r.std_before[i], 1e-6 * r.std_before[i]) << taps[i];
    EXPECT_NEAR(tb.std().item<double>(), 1.0, 1e-4) << taps[i];
    EXPECT_LT((tb - ta * r.scale[i]).abs().max().item<double>(),
              1e-4 * r.scale[i] * ta.abs().max().item<double>())
        << taps[i] << " is the same stream, scaled";
  }
  const torch::Tensor ha = node_output(g, oa, "encoder.features.18.conv");
  const torch::Tensor hb = node_output(g, ob, "encoder.features.18.conv");
  EXPECT_LT((ha - hb).abs().max().item<double>(), 1e-4 * ha.abs().max().item<double>())
      << "the encoder's last feature is unchanged";
}

TEST(SkipBalance, RefusesScalesThatBreakAResidualStream) {
  Model m = Model::random(load_arch("mobilenetv2-unet"), 8);
  std::vector<double> scale(m.arch.encoder.blocks.size(), 1.0);
  scale[2] = 0.5;  // block 3 adds block 2's output: both must share a scale
  EXPECT_THROW(train::rescale_streams(m, scale), Error);
  Model fd = Model::random(load_arch("fastdepth-unet"), 8);
  EXPECT_THROW(train::rescale_streams(fd, {}), Error) << "not a MobileNetV2 encoder";
}

TEST(TorchForms, EveryOpKindHasOne) {
  for (int i = 0; i < int(OpKind::kCount); ++i) EXPECT_NE(train::torch_form(OpKind(i)), nullptr);
  EXPECT_THROW(train::torch_form(OpKind::kCount), Error);
}

TEST(Losses, NormalsFromDepthOfAPlane) {
  // A plane z = 2 + 0.5 x (x in metres at depth 1) seen by a 40x30 camera with f = 30.
  const int w = 40, h = 30;
  const Intrinsics k{30, 30, 20, 15};
  torch::Tensor z = torch::zeros({1, 1, h, w});
  const Intrinsics kk = k;
  // Plane n . P = d with n = (a, 0, -1) normalized: z = d / (a X/Z ... ) -> z = -d / (a u' - 1).
  const double a = 0.5, d = -2;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double u = (x + 0.5 - kk.cx) / kk.fx;
      z[0][0][y][x] = float(d / (a * u - 1));
    }
  const auto [n, valid] = train::normals_from_depth(z, {k}, 1);
  const double len = std::sqrt(a * a + 1);
  EXPECT_NEAR(n[0][0][15][20].item<float>(), a / len, 1e-3);
  EXPECT_NEAR(n[0][1][15][20].item<float>(), 0, 1e-3);
  EXPECT_NEAR(n[0][2][15][20].item<float>(), -1 / len, 1e-3);
  EXPECT_EQ(valid[0][0][0][0].item<float>(), 0) << "no normal at the border";
}

TEST(Losses, GradientTermIsScaleInvariant) {
  const torch::Tensor xi = torch::rand({1, 1, 9, 11}) + 0.1;
  for (int h : {1, 2, 4})
    EXPECT_LT(
        (train::scale_invariant_gradient(xi, h) - train::scale_invariant_gradient(xi * 7.5, h))
            .abs()
            .max()
            .item<float>(),
        1e-5);
}

// Every head predicts 1.2 times the true inverse depth of two views, one at 0.5 m and one at
// 3 m: the log term is the same relative error at both distances, the paper's term is not.
TEST(Losses, LogDepthTermIsTheRelativeErrorAtEveryDistance) {
  const Model m = Model::random(load_arch("small"), 5);
  const Graph g = build_graph(m.arch, 2, 64, 96);
  train::TorchNet net(m);
  torch::NoGradGuard no_grad;
  const std::vector<Intrinsics> k(2, Intrinsics{60, 60, 48, 32});
  std::vector<torch::Tensor> outputs =
      net.forward(g, torch::zeros({2, 64, 96, 3}, torch::kUInt8), k);
  const torch::Tensor depth =
      torch::cat({torch::full({1, 1, 64, 96}, 0.5f), torch::full({1, 1, 64, 96}, 3.0f)});
  double level_weights = 0;
  for (int level = 1; level <= m.arch.levels(); ++level) {
    for (size_t t = 0; t < g.tensors.size(); ++t) {
      if (g.tensors[t].name != "decoder.level" + std::to_string(level) + ".head") continue;
      torch::Tensor raw = outputs[t].clone();
      const torch::Tensor xi =
          torch::cat({torch::full({1, 1}, 1.2 * 2), torch::full({1, 1}, 1.2 / 3)})
              .view({2, 1, 1, 1})
              .expand({2, 1, raw.size(2), raw.size(3)});
      raw.narrow(1, 0, 1).copy_(torch::log(torch::expm1(xi)));  // softplus^-1
      outputs[t] = raw;
    }
    level_weights += std::pow(0.6, level);
  }
  train::LossWeights w;
  const double inverse = train::compute_loss(g, outputs, depth, k, w).depth;
  w.depth_loss = train::DepthLoss::kLog;
  const double log_term = train::compute_loss(g, outputs, depth, k, w).depth;
  EXPECT_NEAR(log_term / level_weights, std::log(1.2), 1e-4);
  EXPECT_NEAR(inverse / level_weights, 0.2 * (2 + 1.0 / 3) / 2, 1e-4);
}

class TrainRun : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("camdepth-train-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static std::vector<train::DataSource> sources() {
    std::vector<train::DataSource> s(1);
    s[0].render = true;
    s[0].scenes = 4;
    s[0].cameras.f_min = 40;
    s[0].cameras.f_max = 70;
    s[0].synth.render.samples_per_axis = 1;
    s[0].synth.render.threads = 1;
    return s;
  }
  static train::TrainOptions options(const fs::path& dir, int steps) {
    train::TrainOptions o;
    o.out_dir = dir.string();
    o.sizes = {{96, 64}};
    o.batch = 2;
    o.steps = steps;
    o.lr = 1e-3;
    o.schedule = "constant";
    o.checkpoint_every = 4;
    o.quiet = true;
    o.threads = 2;
    return o;
  }
  fs::path dir_;
};

// Rendered views of the training scenes, the same every time.
struct FixedBatch {
  torch::Tensor rgb = torch::empty({4, 64, 96, 3}, torch::kUInt8);
  torch::Tensor depth = torch::zeros({4, 1, 64, 96});
  std::vector<Intrinsics> k;
};

FixedBatch fixed_batch() {
  FixedBatch b;
  for (int i = 0; i < 4; ++i) {
    const data::Camera cam{{96, 64}, {55, 55, 48, 32}};
    const data::Sample s = data::render_sample(i % 4, 1000 + i, cam, {}).sample;
    std::memcpy(b.rgb[i].data_ptr<uint8_t>(), s.rgb.data, 96 * 64 * 3);
    b.depth[i][0].copy_(
        torch::from_blob(const_cast<uchar*>(s.depth.data), {64, 96}, torch::kFloat32));
    b.k.push_back(s.k);
  }
  return b;
}

// The loss of a model on the fixed batch.
double fixed_batch_loss(const Model& m) {
  const FixedBatch b = fixed_batch();
  const Graph g = build_graph(m.arch, 4, 64, 96);
  train::TorchNet net(m);
  torch::NoGradGuard no_grad;
  return train::compute_loss(g, net.forward(g, b.rgb, b.k), b.depth, b.k, {}).total.item<double>();
}

// The teacher term of a student model against a teacher on the fixed batch.
double teacher_term(const Model& student, const Model& teacher) {
  const FixedBatch b = fixed_batch();
  const Graph g = build_graph(student.arch, 4, 64, 96);
  train::TorchNet net(student);
  train::EncoderTeacher distill(teacher);
  torch::NoGradGuard no_grad;
  std::map<std::string, torch::Tensor> skips;
  net.forward(g, b.rgb, b.k, &skips);
  return distill.loss(g, b.rgb, b.k, skips).item<double>();
}

TEST_F(TrainRun, LossFallsAndTheExportedModelMatchesTheEngine) {
  auto src = sources();
  const Model init = Model::random(load_arch("small"), 1);
  const train::TrainResult r = train::train(init, src, options(dir_, 40));
  const Model trained = Model::load(r.model_path);
  const double before = fixed_batch_loss(init), after = fixed_batch_loss(trained);
  EXPECT_LT(after, 0.7 * before) << "loss on a fixed batch: " << before << " -> " << after;
  expect_parity(trained, 1, 64, 96, "trained small");
  std::ifstream log(dir_ / "log.jsonl");
  int lines = 0;
  for (std::string l; std::getline(log, l);) {
    const auto j = nlohmann::json::parse(l);
    EXPECT_TRUE(j.contains("loss") && j.contains("images_per_second"));
    ++lines;
  }
  EXPECT_EQ(lines, 40);
}

TEST_F(TrainRun, LogDepthLossNeedsAPositiveInverseDepth) {
  auto src = sources();
  Architecture linear = load_arch("small");
  linear.inverse_depth_softplus = false;
  train::TrainOptions o = options(dir_, 2);
  o.loss.depth_loss = train::DepthLoss::kLog;
  EXPECT_THROW(train::train(Model::random(linear, 1), src, o), Error);
  EXPECT_FALSE(fs::exists(dir_ / "log.jsonl")) << "refused before it trained";
}

TEST_F(TrainRun, BatchPixelsGiveSmallSizesLargerBatches) {
  auto src = sources();
  train::TrainOptions o = options(dir_, 8);
  o.sizes = {{96, 64}, {48, 32}};
  o.batch_pixels = 2 * 96 * 64;
  o.render_augment = 1;  // the camera augmentation must keep every sample at the batch's size
  train::train(Model::random(load_arch("small"), 3), src, o);
  std::ifstream log(dir_ / "log.jsonl");
  std::set<int> widths;
  for (std::string l; std::getline(log, l);) {
    const auto j = nlohmann::json::parse(l);
    const int w = j.at("width"), batch = j.at("batch");
    EXPECT_EQ(batch, w == 96 ? 2 : 8) << "width " << w;
    widths.insert(w);
  }
  EXPECT_EQ(widths.size(), 2u) << "eight steps drew only one of the two sizes";
}

double max_difference(const Model& a, const Model& b) {
  double worst = 0;
  for (const auto& [name, t] : a.tensors)
    for (size_t i = 0; i < t.values.size(); ++i)
      worst = std::max(worst, double(std::abs(t.values[i] - b.tensors.at(name).values[i])));
  return worst;
}

// With the weight average on, so that both the weights (checkpoint) and their average (the
// exported model) must come back.
TEST_F(TrainRun, AKilledRunResumesWhereItStopped) {
  auto src = sources();
  const Model init = Model::random(load_arch("small"), 2);
  auto averaged = [&](const fs::path& dir) {
    train::TrainOptions o = options(dir, 10);
    o.average_decay = 0.9;
    return o;
  };
  train::train(init, src, averaged(dir_ / "straight"));
  // Killed after step 6: the last checkpoint is step 4's, steps 5-6 are lost and redone.
  train::TrainOptions killed = averaged(dir_ / "killed");
  killed.stop_after = 6;
  train::train(init, src, killed);
  EXPECT_FALSE(fs::exists(dir_ / "killed" / "model.safetensors"));
  EXPECT_THROW(train::train(init, src, options(dir_ / "killed", 10)), Error)
      << "resumed without the average it was started with";
  Model other = init;
  other.arch.focal_normalization = 200.f;
  EXPECT_THROW(train::train(other, src, averaged(dir_ / "killed")), Error)
      << "resumed with another architecture than it was started with";
  const train::TrainResult r = train::train(init, src, averaged(dir_ / "killed"));
  EXPECT_EQ(r.first_step, 4);
  for (const char* file : {"checkpoint.safetensors", "model.safetensors"})
    EXPECT_LT(max_difference(Model::load((dir_ / "straight" / file).string()),
                             Model::load((dir_ / "killed" / file).string())),
              1e-4)
        << file << ": the resumed run differs from an uninterrupted one";
  EXPECT_GT(max_difference(Model::load((dir_ / "straight" / "checkpoint.safetensors").string()),
                           Model::load((dir_ / "straight" / "model.safetensors").string())),
            1e-4)
      << "the exported average is the last weights";
}

// A run that changes its data part-way (as the long run of docs/EXPERIMENTS.md did) ends its
// first part with --until and resumes it with the other data: the learning rate must follow
// the whole run's schedule, so that the two parts make the run they would make unbroken.
TEST_F(TrainRun, ARunEndedAtAStepGoesOnAsOneRun) {
  auto src = sources();
  const Model init = Model::random(load_arch("small"), 4);
  auto cosine = [](const fs::path& dir) {
    train::TrainOptions o = options(dir, 8);
    o.schedule = "cosine";
    return o;
  };
  train::train(init, src, cosine(dir_ / "straight"));
  train::TrainOptions first = cosine(dir_ / "parts");
  first.until = 5;
  const train::TrainResult r1 = train::train(init, src, first);
  EXPECT_EQ(r1.last_step, 5);
  EXPECT_EQ(Model::load((dir_ / "parts" / "model.safetensors").string()).version, "step-5");
  train::TrainOptions too_early = cosine(dir_ / "parts");
  too_early.until = 3;
  EXPECT_THROW(train::train(init, src, too_early), Error) << "resumed past the step to end at";
  const train::TrainResult r2 = train::train(init, src, cosine(dir_ / "parts"));
  EXPECT_EQ(r2.first_step, 5);
  EXPECT_LT(max_difference(Model::load((dir_ / "straight" / "model.safetensors").string()),
                           Model::load((dir_ / "parts" / "model.safetensors").string())),
            1e-4)
      << "the run in two parts differs from the unbroken one";
  std::ifstream log(dir_ / "parts" / "log.jsonl");
  double lr_at_5 = 0;
  for (std::string l; std::getline(log, l);) {
    const auto j = nlohmann::json::parse(l);
    if (j.value("step", -1) == 5 && j.contains("lr")) lr_at_5 = j.at("lr");
  }
  EXPECT_NEAR(lr_at_5, cosine(dir_).lr * 0.5 * (1 + std::cos(M_PI * 5 / 8)), 1e-9)
      << "the second part's learning rate is not the whole run's schedule";
}

// The encoder's weights and batch-norm statistics stay bit for bit while the decoder learns,
// and a run resumes only as it was started, since the optimizer's state is per trainable tensor.
TEST_F(TrainRun, AFrozenEncoderKeepsItsWeightsWhileTheDecoderTrains) {
  auto src = sources();
  const Model init = Model::random(load_arch("small"), 5);
  train::TrainOptions o = options(dir_, 6);
  o.freeze_encoder = true;
  o.stop_after = 5;  // killed after step 5: the checkpoint of step 4 is left
  train::train(init, src, o);
  EXPECT_THROW(train::train(init, src, options(dir_, 6)), Error)
      << "resumed without --freeze-encoder";
  o.stop_after = -1;
  const train::TrainResult r = train::train(init, src, o);
  EXPECT_EQ(r.first_step, 4);
  const Model trained = Model::load(r.model_path);
  int encoder_tensors = 0;
  double decoder_change = 0;
  for (const auto& [name, t] : init.tensors) {
    const auto& after = trained.tensors.at(name).values;
    if (is_encoder_tensor(name)) {
      ++encoder_tensors;
      EXPECT_EQ(after, t.values) << name << " changed";
    } else {
      for (size_t i = 0; i < t.values.size(); ++i)
        decoder_change = std::max(decoder_change, double(std::abs(after[i] - t.values[i])));
    }
  }
  EXPECT_GT(encoder_tensors, 0);
  EXPECT_GT(decoder_change, 1e-4) << "the decoder did not train";
}

// The skips are the encoder outputs the decoder reads: one per level of the FastDepth-encoder
// U-Net, each the last point-wise convolution at its resolution.
TEST(Teacher, TheSkipsAreWhatTheDecoderReads) {
  const Graph g = build_graph(load_arch("fastdepth-unet"), 1, 256, 320);
  EXPECT_EQ(train::encoder_skip_nodes(g),
            (std::vector<std::string>{"encoder.1.pw", "encoder.3.pw", "encoder.5.pw",
                                      "encoder.11.pw", "encoder.13.pw"}));
}

// The term is 0 for the teacher's own encoder; with a weight, training pulls the encoder
// towards the teacher's features, which training without it does not; and a run resumes only
// with the teacher weight it was started with.
TEST_F(TrainRun, ATeacherPullsTheEncoderTowardsItsFeatures) {
  const Model init = Model::random(load_arch("small"), 5);
  const Model teacher = Model::random(load_arch("small"), 9);
  EXPECT_NEAR(teacher_term(teacher, teacher), 0.0, 1e-12);
  const double start = teacher_term(init, teacher);
  EXPECT_GT(start, 0.05);

  // Batch norms on their running statistics, so that the features trained are the ones
  // measured (the FastDepth encoder's are folded into its convolutions).
  auto src = sources();
  train::TrainOptions taught = options(dir_ / "taught", 40),
                      untaught = options(dir_ / "untaught", 40);
  taught.freeze_bn = untaught.freeze_bn = true;
  taught.teacher_weight = 1000;
  EXPECT_THROW(train::train(init, src, taught), Error) << "a weight without a teacher";
  taught.stop_after = 5;
  train::train(init, src, taught, {}, &teacher);
  EXPECT_THROW(train::train(init, src, options(dir_ / "taught", 40)), Error)
      << "resumed without the teacher";
  train::TrainOptions heavier = taught;
  heavier.teacher_weight = 2000;
  EXPECT_THROW(train::train(init, src, heavier, {}, &teacher), Error)
      << "resumed with another teacher weight";
  taught.stop_after = -1;
  const Model with = Model::load(train::train(init, src, taught, {}, &teacher).model_path);
  const Model without = Model::load(train::train(init, src, untaught).model_path);
  EXPECT_LT(teacher_term(with, teacher), 0.5 * start);
  EXPECT_LT(teacher_term(with, teacher), 0.5 * teacher_term(without, teacher));
}

TEST(WeightAverage, IsTheMovingAverageWithItsDecayRampingUp) {
  const std::map<std::string, torch::Tensor> first{{"w", torch::tensor({1.0f, -2.0f})}};
  train::WeightAverage average(first, 0.5);
  EXPECT_DOUBLE_EQ(average.decay_at(0), 0.1);  // (1 + 0) / (10 + 0)
  EXPECT_DOUBLE_EQ(average.decay_at(1000), 0.5);
  double expected0 = 1, expected1 = -2;
  for (int step = 0; step < 30; ++step) {
    const float v = float(step);
    average.update({{"w", torch::tensor({v, 2 * v})}}, step);
    const double d = average.decay_at(step);
    expected0 = d * expected0 + (1 - d) * v;
    expected1 = d * expected1 + (1 - d) * 2 * v;
  }
  const torch::Tensor w = average.weights().at("w");
  EXPECT_NEAR(w[0].item<double>(), expected0, 1e-4);
  EXPECT_NEAR(w[1].item<double>(), expected1, 1e-4);
  EXPECT_THROW(average.assign({{"w", torch::zeros({3})}}), Error);
  EXPECT_THROW(train::WeightAverage(first, 1.0), Error);
}

TEST_F(TrainRun, TorchvisionEncoderWeightsLoad) {
  Model m = Model::random(load_arch("resnet18"), 1);
  SafetensorsFile tv;
  for (const auto& [name, t] : m.tensors)
    if (name.rfind("encoder.", 0) == 0) {
      StoredTensor c = t;
      for (float& v : c.values) v = 0.25f;
      tv.tensors[name.substr(8)] = c;
    }
  tv.tensors["fc.weight"] = {{2, 2}, {1, 2, 3, 4}};  // the classifier is ignored
  fs::create_directories(dir_);
  const std::string path = (dir_ / "resnet18.safetensors").string();
  write_safetensors(path, tv);
  load_encoder(m, path);
  EXPECT_EQ(m.tensors.at("encoder.layer1.0.conv1.weight").values[0], 0.25f);
  tv.tensors.erase("layer4.1.bn2.bias");
  write_safetensors(path, tv);
  EXPECT_THROW(load_encoder(m, path), Error);
}

}  // namespace
}  // namespace camdepth::test
