// Whole networks with random weights: the OpenCL executor against the C++ reference, and the
// Engine end to end (resize, pad, network, crop and resize back) against the same pipeline
// built from reference parts.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "engine/engine.h"
#include "engine/error.h"
#include "engine/executor.h"
#include "engine/reference_executor.h"
#include "tests/testutil.h"

namespace camdepth::test {
namespace {

Architecture load_arch(const std::string& name) {
  std::ifstream in(std::string(CAMDEPTH_SOURCE_DIR) + "/models/arch/" + name + ".json");
  return Architecture::from_json(nlohmann::json::parse(in));
}

std::vector<uint8_t> random_rgb(std::mt19937& rng, size_t bytes) {
  std::vector<uint8_t> v(bytes);
  for (auto& b : v) b = uint8_t(rng());
  return v;
}

float max_abs(const std::vector<float>& v) {
  float m = 0;
  for (float x : v) m = std::max(m, std::abs(x));
  return m;
}

std::vector<float> channels(const ref::Tensor& t, int c0, int count) {
  std::vector<float> out;
  for (int n = 0; n < t.n; ++n)
    for (int c = c0; c < c0 + count; ++c)
      for (int y = 0; y < t.h; ++y)
        for (int x = 0; x < t.w; ++x) out.push_back(t.at(n, c, y, x));
  return out;
}

void compare_network(const Architecture& arch, int n, int h, int w, int valid_w, int valid_h) {
  std::mt19937 rng(17);
  const Model model = Model::random(arch, 5);
  const auto weights = model.folded();
  const Graph g = build_graph(arch, n, h, w);
  const std::vector<uint8_t> rgb = random_rgb(rng, size_t(n) * valid_w * valid_h * 3);
  std::vector<Intrinsics> k;
  for (int i = 0; i < n; ++i) k.push_back({60.0 + 40 * i, 70.0 + 20 * i, w * 0.4 + i, h * 0.6 - i});
  std::vector<ref::Tensor> want_all;
  const ReferenceOutputs want = run_reference(g, weights, rgb, valid_w, valid_h, k, &want_all);

  const PackedWeights packed = pack_weights(device(), g, weights);
  // Every intermediate tensor first, so a failure names the first op that goes wrong.
  {
    Executor each(device(), g, packed, /*share_buffers=*/false);
    cl::Buffer drgb(device().context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, rgb.size(),
                    const_cast<uint8_t*>(rgb.data()));
    each.enqueue(drgb, valid_w, valid_h, k);
    device().queue().finish();
    for (size_t t = 0; t < g.tensors.size(); ++t) {
      // Blocked concats hold padding lanes between segments: map channels back.
      const ref::Tensor got =
          download(each.tensor(int(t)), physical_channels(g, {int(t), -1}), g.tensors[t].c);
      const float scale = std::max(1.f, max_abs(want_all[t].data));
      expect_close(got.data, want_all[t].data, 1e-4f * scale, 1e-3f, "tensor " + g.tensors[t].name);
      if (::testing::Test::HasFailure()) return;
    }
  }
  Executor ex(device(), g, packed);
  cl::Buffer drgb(device().context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, rgb.size(),
                  const_cast<uint8_t*>(rgb.data()));
  const std::string what =
      arch.name + " n=" + std::to_string(n) + " " + std::to_string(w) + "x" + std::to_string(h);
  for (int run = 0; run < 2; ++run) {  // the second run reuses planned buffers
    ex.enqueue(drgb, valid_w, valid_h, k);
    device().queue().finish();
    const ref::Tensor depth = download(ex.tensor(g.depth_output), 2);
    const ref::Tensor normals = download(ex.tensor(g.normals_output), 5);
    const std::vector<float> xi = channels(want.depth, 0, 1);
    ASSERT_GT(max_abs(xi), 1e-3f) << what << ": degenerate test, inverse depth is all ~0";
    expect_close(channels(depth, 0, 1), xi, 1e-4f * max_abs(xi), 1e-3f, what + " inverse depth");
    expect_close(channels(depth, 1, 1), channels(want.depth, 1, 1), 1e-4f, 1e-3f,
                 what + " confidence");
    expect_close(channels(normals, 2, 3), channels(want.normals, 2, 3), 1e-3f, 1e-3f,
                 what + " normals");
  }
}

TEST(Network, SmallArchitectureMatchesReference) {
  compare_network(load_arch("small"), 2, 64, 96, 90, 61);
}

TEST(Network, SmallWithoutCamConvsFocalNormalizedBilinearMatchesReference) {
  Architecture a = load_arch("small");
  a.camconv = false;
  a.focal_normalization = 100.f;
  a.decoder.upsample_prediction_upconv = false;
  a.decoder.convs_per_level = 2;
  a.decoder.activation = Activation::kElu;
  a.inverse_depth_softplus = false;
  compare_network(a, 1, 96, 64, 64, 96);
}

TEST(Network, ResNet50MatchesReference) {
  compare_network(load_arch("resnet50"), 1, 64, 96, 77, 64);
}

TEST(Network, FastDepthEncoderUNetMatchesReference) {
  compare_network(load_arch("fastdepth-unet"), 2, 64, 96, 90, 61);
}

// Inverted residuals, the stride-2 layers' one-sided padding and the 1280-wide last 1x1.
TEST(Network, MobileNetV2EncoderUNetMatchesReference) {
  compare_network(load_arch("mobilenetv2-unet"), 1, 64, 96, 90, 61);
}

TEST(Network, FastDepthMatchesReference) {
  compare_network(load_arch("fastdepth"), 1, 96, 64, 61, 90);
}

TEST(Network, BatchNormFoldingMatchesUnfoldedReference) {
  // The stem conv followed by its batch-norm, computed unfolded, against the folded weights.
  const Architecture arch = load_arch("resnet18");
  const Model m = Model::random(arch, 9);
  std::mt19937 rng(2);
  const ref::Tensor in = random_tensor(rng, 1, 3, 21, 19);
  const auto& w = m.tensors.at("encoder.conv1.weight").values;
  const int cout = 64;
  ref::Tensor raw(1, cout, 11, 10), want(1, cout, 11, 10), got(1, cout, 11, 10);
  ref::conv2d(ref::whole(in), w.data(), nullptr, cout, 7, 2, 3, Activation::kNone, 0, nullptr,
              ref::whole(raw));
  const auto& g = m.tensors.at("encoder.bn1.weight").values;
  const auto& b = m.tensors.at("encoder.bn1.bias").values;
  const auto& mu = m.tensors.at("encoder.bn1.running_mean").values;
  const auto& var = m.tensors.at("encoder.bn1.running_var").values;
  for (int c = 0; c < cout; ++c)
    for (int y = 0; y < 11; ++y)
      for (int x = 0; x < 10; ++x)
        want.at(0, c, y, x) =
            std::max(0.f, (raw.at(0, c, y, x) - mu[c]) / std::sqrt(var[c] + 1e-5f) * g[c] + b[c]);
  const ConvWeights f = m.folded().at("encoder.conv1");
  ref::conv2d(ref::whole(in), f.weight.data(), f.bias.data(), cout, 7, 2, 3, Activation::kRelu, 0,
              nullptr, ref::whole(got));
  expect_close(got.data, want.data, 1e-5f, 1e-5f, "stem conv + bn");
}

// The engine's whole path for a batch of two images of other sizes and cameras, against the
// same steps done with reference parts.
TEST(Engine, PredictBatchMatchesReferencePipeline) {
  const Architecture arch = load_arch("small");
  EngineOptions opt;
  opt.resolution.longest_side = 96;
  const auto engine = Engine::create(Model::random(arch, 11), opt);
  std::mt19937 rng(4);
  std::vector<cv::Mat> images;
  for (int i = 0; i < 2; ++i) {
    cv::Mat im(101, 135, CV_8UC3);
    cv::randu(im, 0, 255);
    images.push_back(im);
  }
  const std::vector<Intrinsics> k = {{120, 110, 70, 40}, {60, 62, 20.5, 90}};
  const std::vector<Prediction> got = engine->predict_batch(images, k);
  ASSERT_EQ(got.size(), 2u);

  const auto weights = Model::random(arch, 11).folded();
  for (int i = 0; i < 2; ++i) {
    const Geometry& geo = got[i].geometry;
    ASSERT_EQ(geo.valid_width, 96);
    ASSERT_EQ(geo.valid_height, 72);
    ASSERT_EQ(geo.padded_width, 96);
    ASSERT_EQ(geo.padded_height, 96);
    EXPECT_NEAR(geo.network_intrinsics.fx, k[i].fx * 96.0 / 135, 1e-9);
    EXPECT_NEAR(geo.network_intrinsics.cy, k[i].cy * 72.0 / 101, 1e-9);
    cv::Mat small;
    cv::resize(images[i], small, cv::Size(96, 72), 0, 0, cv::INTER_AREA);
    const std::vector<uint8_t> rgb(small.data, small.data + small.total() * 3);
    const Graph g = build_graph(arch, 1, 96, 96);
    const ReferenceOutputs r = run_reference(g, weights, rgb, 96, 72, {geo.network_intrinsics});
    std::vector<float> dc(size_t(2) * 135 * 101), nr(size_t(3) * 135 * 101);
    const float sx = float(96.0 / 135 * r.depth.w / 96), sy = float(72.0 / 101 * r.depth.h / 96);
    ref::sample_output(ref::whole(r.depth), 0, 0, 2, sx, sy, false, false, 135, 101, dc.data());
    const float nsx = float(96.0 / 135 * r.normals.w / 96),
                nsy = float(72.0 / 101 * r.normals.h / 96);
    ref::sample_output(ref::whole(r.normals), 0, 2, 3, nsx, nsy, true, true, 135, 101, nr.data());
    const std::vector<float> xi(dc.begin(), dc.begin() + 135 * 101);
    const std::vector<float> conf(dc.begin() + 135 * 101, dc.end());
    const cv::Mat& id = got[i].inverse_depth;
    ASSERT_EQ(id.cols, 135);
    ASSERT_EQ(id.rows, 101);
    expect_close(std::vector<float>(id.begin<float>(), id.end<float>()), xi, 1e-4f * max_abs(xi),
                 1e-3f, "engine inverse depth, image " + std::to_string(i));
    expect_close(
        std::vector<float>(got[i].confidence.begin<float>(), got[i].confidence.end<float>()), conf,
        1e-4f, 1e-3f, "engine confidence, image " + std::to_string(i));
    ASSERT_TRUE(got[i].normals.isContinuous());
    const float* n0 = got[i].normals.ptr<float>();
    expect_close(std::vector<float>(n0, n0 + nr.size()), nr, 1e-3f, 1e-3f,
                 "engine normals, image " + std::to_string(i));
  }
}

TEST(Engine, MixedSizesInOneBatchMatchSinglePredictions) {
  EngineOptions opt;
  opt.resolution.longest_side = 64;
  const auto engine = Engine::create(Model::random(load_arch("small"), 2), opt);
  std::vector<cv::Mat> images;
  for (cv::Size s : {cv::Size(80, 60), cv::Size(45, 90), cv::Size(80, 60)}) {
    cv::Mat im(s, CV_8UC3);
    cv::randu(im, 0, 255);
    images.push_back(im);
  }
  const std::vector<Intrinsics> k = {{70, 70, 40, 30}, {50, 55, 20, 47}, {90, 80, 35, 33}};
  const auto batch = engine->predict_batch(images, k);
  for (size_t i = 0; i < images.size(); ++i) {
    const Prediction one = engine->predict(images[i], k[i]);
    ASSERT_EQ(batch[i].inverse_depth.size(), images[i].size());
    expect_close(
        std::vector<float>(batch[i].inverse_depth.begin<float>(),
                           batch[i].inverse_depth.end<float>()),
        std::vector<float>(one.inverse_depth.begin<float>(), one.inverse_depth.end<float>()), 1e-6f,
        1e-5f, "image " + std::to_string(i));
  }
}

// Plans of one input size share activation buffers (a smaller batch runs in the buffers of
// the largest): batches of 4, 1, 2 and 4 again in turn must each give what a fresh engine gives
// for every image alone.
TEST(Engine, BatchSizesSharingBuffersKeepTheirResults) {
  EngineOptions opt;
  opt.resolution.longest_side = 64;
  const Model model = Model::random(load_arch("small"), 4);
  const auto engine = Engine::create(model, opt);
  const auto fresh = Engine::create(model, opt);
  std::vector<cv::Mat> images;
  std::vector<Intrinsics> k;
  for (int i = 0; i < 4; ++i) {
    cv::Mat im(48, 64, CV_8UC3);
    cv::randu(im, 0, 255);
    images.push_back(im);
    k.push_back({60.0 + 10 * i, 60.0 + 10 * i, 32, 24});
  }
  for (int n : {4, 1, 2, 4, 3}) {
    const std::vector<cv::Mat> some(images.begin(), images.begin() + n);
    const std::vector<Intrinsics> ks(k.begin(), k.begin() + n);
    const auto batch = engine->predict_batch(some, ks);
    for (int i = 0; i < n; ++i) {
      const Prediction one = fresh->predict(images[i], k[i]);
      expect_close(
          std::vector<float>(batch[i].inverse_depth.begin<float>(),
                             batch[i].inverse_depth.end<float>()),
          std::vector<float>(one.inverse_depth.begin<float>(), one.inverse_depth.end<float>()),
          1e-6f, 1e-5f, "batch " + std::to_string(n) + " image " + std::to_string(i));
    }
  }
}

TEST(Engine, ConcurrentCallersGetTheirOwnResults) {
  const auto engine = Engine::create(Model::random(load_arch("small"), 2));
  std::vector<cv::Mat> images;
  std::vector<Intrinsics> k;
  std::vector<cv::Mat> want;
  for (int i = 0; i < 4; ++i) {
    cv::Mat im(50 + 7 * i, 70 - 5 * i, CV_8UC3);
    cv::randu(im, 0, 255);
    images.push_back(im);
    k.push_back({60.0 + 10 * i, 60.0 + 10 * i, 30.0 + i, 25.0 - i});
    want.push_back(engine->predict(im, k.back()).inverse_depth);
  }
  std::vector<std::thread> threads;
  std::vector<int> mismatches(4, 0);
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int r = 0; r < 3; ++r) {
        const int i = (t + r) % 4;
        const cv::Mat got = engine->predict(images[i], k[i]).inverse_depth;
        if (got.size() != want[i].size() || cv::norm(got, want[i], cv::NORM_INF) > 1e-6)
          ++mismatches[t];
      }
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(mismatches[t], 0) << "thread " << t;
}

TEST(Engine, RejectsBadInputWithClearErrors) {
  const auto engine = Engine::create(Model::random(load_arch("small"), 1));
  EXPECT_EQ(engine->info().parameters, Model::random(load_arch("small"), 1).parameter_count());
  const cv::Mat ok(48, 64, CV_8UC3, cv::Scalar(10, 20, 30));
  auto expect_invalid = [&](const cv::Mat& im, Intrinsics k, const std::string& needle) {
    try {
      engine->predict(im, k);
      ADD_FAILURE() << "accepted; expected an error mentioning " << needle;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_invalid(cv::Mat(), {50, 50, 32, 24}, "empty");
  expect_invalid(cv::Mat(48, 64, CV_8UC1), {50, 50, 32, 24}, "RGB");
  expect_invalid(ok, {0, 50, 32, 24}, "focal");
  expect_invalid(ok, {-5, -5, 32, 24}, "focal");
  expect_invalid(ok, {NAN, 50, 32, 24}, "fx");
  expect_invalid(ok, {50, INFINITY, 32, 24}, "fy");
  expect_invalid(ok, {50, 50, 1e6, 24}, "cx");
  expect_invalid(ok, {50, 50, 32, -500}, "cy");
  EXPECT_NO_THROW(engine->predict(ok, {50, 50, 32, 24}));
  EngineOptions small_limit;
  small_limit.limits.max_pixels = 1000;
  const auto limited = Engine::create(Model::random(load_arch("small"), 1), small_limit);
  try {
    limited->predict(ok, {50, 50, 32, 24});
    ADD_FAILURE() << "accepted an image over the pixel limit";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("maximum"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace camdepth::test
