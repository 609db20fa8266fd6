// Every OpenCL kernel against its plain C++ reference, on random shapes with odd sizes that
// are not multiples of any work-group or tile size. Fixed seeds; parameters in every message.
#include <cmath>
#include <set>
#include <sstream>

#include "engine/error.h"
#include "engine/ops/op.h"
#include "tests/testutil.h"

namespace camdepth::test {
namespace {

using ref::whole;

struct ConvCase {
  int n, cin, cout, h, w, k, stride;
  Activation act;
  bool residual;
  int pad = -1;   // top and left; -1: k / 2
  int extra = 0;  // more on the bottom and right (TensorFlow's SAME at stride 2: pad 0, extra 1)
  std::string str() const {
    std::ostringstream o;
    o << "n=" << n << " cin=" << cin << " cout=" << cout << " h=" << h << " w=" << w << " k=" << k
      << " stride=" << stride << " pad=" << (pad < 0 ? k / 2 : pad) << "+" << extra
      << " act=" << activation_name(act) << " residual=" << residual;
    return o.str();
  }
};

std::vector<ConvCase> conv_cases(bool plain) {
  std::mt19937 rng(plain ? 7 : 42);
  const int cins[] = {1, 3, 16, 21, 37, 64};
  const int couts[] = {2, 5, 16, 32, 40, 48, 70};
  const int ks[] = {1, 3, 3, 5, 7};
  std::vector<ConvCase> out;
  for (int i = 0; i < 14; ++i) {
    ConvCase c;
    c.n = 1 + int(rng() % 2);
    c.cin = plain ? 1 + int(rng() % 4) : cins[rng() % 6];
    c.cout = couts[rng() % 7];
    c.h = 1 + int(rng() % 23);
    c.w = 1 + int(rng() % 29);
    c.k = ks[rng() % 5];
    c.stride = 1 + int(rng() % 2);
    c.act = static_cast<Activation>(rng() % 4);
    c.residual = !plain && rng() % 2;
    if (rng() % 3 == 0) c.pad = int(rng() % (c.k / 2 + 2));  // "valid", smaller and larger pads
    if ((c.h + 2 * std::max(c.pad, 0) < c.k) || (c.w + 2 * std::max(c.pad, 0) < c.k)) c.pad = -1;
    out.push_back(c);
  }
  out.push_back({1, plain ? 3 : 64, 64, 17, 33, 3, 1, Activation::kRelu, !plain});
  out.push_back({2, plain ? 3 : 32, 16, 9, 8, plain ? 7 : 3, 2, Activation::kLeakyRelu, false});
  // MobileNetV2's stem and TensorFlow's SAME: nothing on the top and left, one on the bottom
  // and right; odd and even sizes.
  out.push_back({1, 3, 32, 16, 22, 3, 2, Activation::kRelu6, false, 0, 1});
  out.push_back({2, plain ? 3 : 21, 40, 13, 9, 3, 2, Activation::kRelu6, !plain, 0, 1});
  out.push_back({1, plain ? 2 : 37, 16, 7, 12, 5, 2, Activation::kNone, false, 1, 1});
  // Point-wise convolutions of 5 and 17 output blocks (80, 272: one block per work-item).
  out.push_back({1, plain ? 3 : 37, 80, 5, 11, 1, 1, Activation::kRelu6, !plain});
  out.push_back({2, plain ? 3 : 64, 272, 3, 9, 1, 1, Activation::kRelu, false});
  return out;
}

// Winograd's cases: 3x3, stride 1, padding 1; odd and even sizes down to one pixel, widths
// that are not whole work-items of tiles, 1 to 3 output blocks per item, padded channels.
std::vector<ConvCase> winograd_cases() {
  std::mt19937 rng(99);
  const int cins[] = {16, 21, 37, 64, 70, 96};
  const int couts[] = {16, 32, 40, 48, 70, 96};
  std::vector<ConvCase> out;
  for (int i = 0; i < 12; ++i) {
    ConvCase c;
    c.n = 1 + int(rng() % 2);
    c.cin = cins[rng() % 6];
    c.cout = couts[rng() % 6];
    c.h = 1 + int(rng() % 23);
    c.w = 1 + int(rng() % 37);
    c.k = 3;
    c.stride = 1;
    c.act = static_cast<Activation>(rng() % 4);
    c.residual = rng() % 2;
    out.push_back(c);
  }
  out.push_back({1, 64, 64, 1, 1, 3, 1, Activation::kNone, true});
  out.push_back({2, 128, 48, 31, 2, 3, 1, Activation::kRelu, false});
  // Big enough to run in several bands of tile rows on the CPU row's 8 MiB band budget,
  // the last one partial.
  out.push_back({2, 96, 96, 121, 77, 3, 1, Activation::kElu, true});
  return out;
}

void run_conv_case(const ConvCase& c, bool plain,
                   ConvAlgorithm algorithm = ConvAlgorithm::kDirect) {
  std::mt19937 rng(1234 + c.cin * 31 + c.cout * 7 + c.h + c.w);
  const ref::Tensor in = random_tensor(rng, c.n, c.cin, c.h, c.w);
  const int pad = c.pad < 0 ? c.k / 2 : c.pad;
  const int oh = (c.h + 2 * pad + c.extra - c.k) / c.stride + 1;
  const int ow = (c.w + 2 * pad + c.extra - c.k) / c.stride + 1;
  ConvWeights w;
  w.weight = random_floats(rng, size_t(c.cout) * c.cin * c.k * c.k);
  w.bias = random_floats(rng, c.cout);
  const ref::Tensor res = random_tensor(rng, c.n, c.cout, oh, ow);

  ref::Tensor want(c.n, c.cout, oh, ow);
  const ref::ConstSlice rs = whole(res);
  ref::conv2d(whole(in), w.weight.data(), w.bias.data(), c.cout, c.k, c.stride, pad, c.act, 0.1f,
              c.residual ? &rs : nullptr, whole(want));

  const Layout in_layout = plain ? Layout::kPlain : Layout::kBlocked16;
  // Views inside larger tensors: input at offset 1, output and residual at block offset 1.
  const DeviceTensor din = upload(in, in_layout, pad + c.extra + 1, 1, 0);
  const DeviceTensor dres = upload(res, Layout::kBlocked16, 0, 1, 0);
  const DeviceTensor dout =
      alloc(c.n, c.cout, oh, ow, Layout::kBlocked16, 1, 1, (c.cout + 15) / 16 + 2);
  const PackedConv p = pack_conv(device(), w, c.cin, c.cout, c.k, c.stride, plain,
                                 identity_channels(c.cin, in_layout), pad, algorithm);
  EXPECT_EQ(p.winograd, algorithm == ConvAlgorithm::kWinograd) << c.str();
  const ConvScratch scratch = make_conv_scratch(device(), conv_scratch_size(device(), p, dout));
  enqueue_conv(device(), p, din, dout, c.residual ? &dres : nullptr, c.act, 0.1f, &scratch);
  expect_close(download(dout, c.cout).data, want.data, 1e-3f, 1e-4f, c.str());
  // The blocks beside the view (another segment of a concatenation) keep what they held.
  for (int beside : {dout.offset - 1, dout.offset + dout.span}) {
    DeviceTensor other = dout;
    other.offset = beside;
    other.span = 1;
    for (float v : download(other, 16).data)
      ASSERT_TRUE(std::isnan(v)) << c.str() << ": block " << beside << " was written";
  }
}

TEST(OpRegistry, EveryKindHasOneCompleteRecord) {
  std::set<std::string> names;
  for (int i = 0; i < int(OpKind::kCount); ++i) {
    const OpDef& op = op_def(OpKind(i));
    EXPECT_EQ(int(op.kind), i);
    EXPECT_TRUE(op.enqueue && op.reference) << op.name << " lacks its kernel or its reference";
    EXPECT_TRUE(names.insert(op.name).second) << "two ops are called " << op.name;
    if (op.has_weights()) {
      EXPECT_TRUE(op.pack && op.flops) << op.name << " has weights but no packing or FLOPs";
    }
  }
  EXPECT_THROW(op_def(OpKind::kCount), Error);
}

TEST(Conv2d, BlockedMatchesReference) {
  for (const ConvCase& c : conv_cases(false)) run_conv_case(c, false);
}

TEST(Conv2d, WinogradMatchesReference) {
  for (const ConvCase& c : winograd_cases()) run_conv_case(c, false, ConvAlgorithm::kWinograd);
}

TEST(Conv2d, WinogradRefusesOtherShapes) {
  ConvWeights w{std::vector<float>(16 * 16 * 25, 0.f), std::vector<float>(16, 0.f)};
  EXPECT_THROW(pack_conv(device(), w, 16, 16, 5, 1, false,
                         identity_channels(16, Layout::kBlocked16), -1, ConvAlgorithm::kWinograd),
               Error);
}

TEST(Conv2d, PlainInputMatchesReference) {
  for (const ConvCase& c : conv_cases(true)) run_conv_case(c, true);
}

TEST(Conv2d, ConcatenatedInputWithPaddedSegments) {
  // Input of two segments, each padded to 16 lanes on the device: 6 maps + 21 features
  // (blocks of 6, 16 and 5 lanes), and 6 + 37 (6, 16, 16, 5), 3x3 directly and by Winograd,
  // and 1x1. The 3x3 kernels skip the unused lanes of the first and the last block; the 1x1
  // kernels compute them whole.
  struct Case {
    int features;
    ConvAlgorithm algorithm;
    int kernel;
  };
  for (const Case& k :
       {Case{21, ConvAlgorithm::kDirect, 3}, Case{37, ConvAlgorithm::kDirect, 3},
        Case{21, ConvAlgorithm::kWinograd, 3}, Case{37, ConvAlgorithm::kWinograd, 3},
        Case{21, ConvAlgorithm::kDirect, 1}, Case{37, ConvAlgorithm::kDirect, 1}}) {
    std::mt19937 rng(5 + k.features);
    const int n = 1, h = 11, w = 13, cout = 24, cin = 6 + k.features, taps = k.kernel * k.kernel;
    const ref::Tensor cat = random_tensor(rng, n, cin, h, w);
    ConvWeights wt{random_floats(rng, size_t(cout) * cin * taps), random_floats(rng, cout)};
    ref::Tensor want(n, cout, h, w);
    ref::conv2d(whole(cat), wt.weight.data(), wt.bias.data(), cout, k.kernel, 1, k.kernel / 2,
                Activation::kNone, 0, nullptr, whole(want));
    std::vector<int> map;
    const int feature_lanes = (k.features + 15) / 16 * 16;
    for (int i = 0; i < 16; ++i) map.push_back(i < 6 ? i : -1);
    for (int i = 0; i < feature_lanes; ++i) map.push_back(i < k.features ? 6 + i : -1);
    const int blocks = static_cast<int>(map.size()) / 16;
    const DeviceTensor din = alloc(n, blocks * 16, h, w, Layout::kBlocked16, 1, 0, blocks, 0.f);
    std::vector<float> host(din.floats(), 0.f);
    for (size_t p = 0; p < map.size(); ++p)
      for (int y = 0; y < h && map[p] >= 0; ++y)
        for (int x = 0; x < w; ++x) host[din.index(0, int(p), y, x)] = cat.at(0, map[p], y, x);
    device().queue().enqueueWriteBuffer(din.buffer, CL_TRUE, 0, host.size() * 4, host.data());
    const PackedConv p =
        pack_conv(device(), wt, cin, cout, k.kernel, 1, false, map, -1, k.algorithm);
    EXPECT_EQ(p.first_lanes, 6);
    EXPECT_EQ(p.last_lanes, 5);
    const DeviceTensor dout = alloc(n, cout, h, w, Layout::kBlocked16, 0);
    const ConvScratch scratch = make_conv_scratch(device(), conv_scratch_size(device(), p, dout));
    enqueue_conv(device(), p, din, dout, nullptr, Activation::kNone, 0, &scratch);
    expect_close(download(dout, cout).data, want.data, 1e-3f, 1e-4f,
                 "concat 6+" + std::to_string(k.features) + " -> 24, " + std::to_string(k.kernel) +
                     "x" + std::to_string(k.kernel) + " " + (p.winograd ? "Winograd" : "direct"));
  }
}

TEST(Deconv4x4s2, MatchesReference) {
  std::mt19937 rng(99);
  const int cins[] = {2, 5, 16, 32, 45};
  const int couts[] = {2, 5, 16, 32, 48};
  for (int i = 0; i < 12; ++i) {
    const int n = 1 + int(rng() % 2), cin = cins[rng() % 5], cout = couts[rng() % 5];
    const int h = 1 + int(rng() % 13), w = 1 + int(rng() % 17);
    const Activation act = static_cast<Activation>(rng() % 4);
    std::ostringstream what;
    what << "n=" << n << " cin=" << cin << " cout=" << cout << " h=" << h << " w=" << w
         << " act=" << activation_name(act);
    const ref::Tensor in = random_tensor(rng, n, cin, h, w);
    ConvWeights wt{random_floats(rng, size_t(cin) * cout * 16), random_floats(rng, cout)};
    ref::Tensor want(n, cout, 2 * h, 2 * w);
    ref::deconv4x4s2(whole(in), wt.weight.data(), wt.bias.data(), cout, act, 0.1f, whole(want));
    const DeviceTensor din = upload(in, Layout::kBlocked16, 1, 1, 0);
    const DeviceTensor dout = alloc(n, cout, 2 * h, 2 * w, Layout::kBlocked16, 1, 2, 0);
    const PackedConv p =
        pack_deconv(device(), wt, cin, cout, identity_channels(cin, Layout::kBlocked16));
    enqueue_deconv(device(), p, din, dout, act, 0.1f);
    expect_close(download(dout, cout).data, want.data, 1e-3f, 1e-4f, what.str());
  }
}

TEST(Depthwise, MatchesReference) {
  // 3x3 and 5x5, stride 1 and 2 (kernels compiled for their shape), one 7x7 (the run-time
  // kernel), explicit per-side padding (FastDepth's symmetric ones, MobileNetV2's (0, 0, 1, 1)
  // for stride 2, and others), every activation, views at offsets.
  std::mt19937 rng(77);
  const int channels[] = {1, 5, 16, 21, 40};
  for (int i = 0; i < 16; ++i) {
    const int n = 1 + int(rng() % 2), c = channels[rng() % 5];
    const int k = i == 1 ? 7 : rng() % 2 ? 3 : 5, stride = 1 + int(rng() % 2);
    const int h = k + int(rng() % 19), w = k + int(rng() % 23);
    Padding pad{int(rng() % (k / 2 + 1)), int(rng() % (k / 2 + 1)), int(rng() % (k / 2 + 1)),
                int(rng() % (k / 2 + 1))};
    if (i == 0) pad = {0, 0, 1, 1};
    const Activation act = static_cast<Activation>(rng() % 5);
    std::ostringstream what;
    what << "n=" << n << " c=" << c << " h=" << h << " w=" << w << " k=" << k
         << " stride=" << stride << " pad=(" << pad.top << "," << pad.left << "," << pad.bottom
         << "," << pad.right << ") act=" << activation_name(act);
    const int oh = (h + pad.top + pad.bottom - k) / stride + 1;
    const int ow = (w + pad.left + pad.right - k) / stride + 1;
    const ref::Tensor in = random_tensor(rng, n, c, h, w);
    // Values past 6 so that ReLU6 clips.
    ConvWeights wt{random_floats(rng, size_t(c) * k * k, -3.f, 3.f), random_floats(rng, c)};
    ref::Tensor want(n, c, oh, ow);
    ref::depthwise_conv2d(whole(in), wt.weight.data(), wt.bias.data(), k, stride, pad, act, 0.1f,
                          whole(want));
    const DeviceTensor din = upload(in, Layout::kBlocked16, pad.max() + int(rng() % 2), 1, 0);
    const DeviceTensor dout = alloc(n, c, oh, ow, Layout::kBlocked16, 1, 1, 0);
    const PackedConv p =
        pack_depthwise(device(), wt, c, k, stride, pad, identity_channels(c, Layout::kBlocked16));
    enqueue_depthwise(device(), p, din, dout, act, 0.1f);
    expect_close(download(dout, c).data, want.data, 1e-4f, 1e-4f, what.str());
  }
}

TEST(UpsampleNearest, MatchesReferenceWithAndWithoutResidual) {
  std::mt19937 rng(8);
  for (int i = 0; i < 8; ++i) {
    const int n = 1 + int(rng() % 2), c = 1 + int(rng() % 40), h = 1 + int(rng() % 15),
              w = 1 + int(rng() % 17);
    const bool residual = i % 2 == 1;
    std::ostringstream what;
    what << "n=" << n << " c=" << c << " h=" << h << " w=" << w << " residual=" << residual;
    const ref::Tensor in = random_tensor(rng, n, c, h, w);
    const ref::Tensor res = random_tensor(rng, n, c, 2 * h, 2 * w);
    ref::Tensor want(n, c, 2 * h, 2 * w);
    const ref::ConstSlice rs = whole(res);
    ref::upsample_nearest(whole(in), residual ? &rs : nullptr, whole(want));
    const DeviceTensor din = upload(in, Layout::kBlocked16, 1, 1, 0);
    const DeviceTensor dres = upload(res, Layout::kBlocked16, 2, 0, 0);
    const DeviceTensor dout = alloc(n, c, 2 * h, 2 * w, Layout::kBlocked16, 0, 1, 0);
    enqueue_upsample_nearest(device(), din, dout, residual ? &dres : nullptr);
    expect_close(download(dout, c).data, want.data, 1e-6f, 1e-6f, what.str());
  }
}

TEST(DepthHeads, MatchesReference) {
  std::mt19937 rng(21);
  for (int i = 0; i < 6; ++i) {
    const int n = 1 + int(rng() % 2), h = 1 + int(rng() % 19), w = 1 + int(rng() % 23);
    std::ostringstream what;
    what << "n=" << n << " h=" << h << " w=" << w;
    ref::Tensor depth = random_tensor(rng, n, 1, h, w);
    // Depths of 0.5-4.5 m, with a few pixels of no depth (the network's ReLU gave 0).
    for (float& v : depth.data) v = v < -0.9f ? 0.f : 2.5f + 2.f * v;
    std::vector<Intrinsics> k;
    for (int s = 0; s < n; ++s) k.push_back({0.9 * w + s, 1.1 * w, 0.45 * w + s, 0.55 * h});
    const std::optional<float> fn = i % 2 ? std::optional<float>(0.8f * w) : std::nullopt;
    ref::Tensor want(n, 5, h, w);
    ref::depth_heads(whole(depth), fn, k, whole(want));
    std::vector<cl_float4> ks;
    std::vector<float> scale;
    for (const Intrinsics& ki : k) {
      ks.push_back({{float(ki.fx), float(ki.fy), float(ki.cx), float(ki.cy)}});
      scale.push_back(fn ? float(*fn / ki.mean_focal()) : 1.f);
    }
    cl::Buffer kbuf(device().context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                    ks.size() * sizeof(cl_float4), ks.data());
    cl::Buffer sbuf(device().context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                    scale.size() * sizeof(float), scale.data());
    const DeviceTensor din = upload(depth, Layout::kBlocked16, 1, 1, 0);
    const DeviceTensor dout = alloc(n, 5, h, w, Layout::kPlain, 0);
    enqueue_depth_heads(device(), din, kbuf, sbuf, dout);
    expect_close(download(dout, 5).data, want.data, 1e-4f, 1e-4f, what.str());
  }
}

TEST(MaxPool3x3s2, MatchesReference) {
  std::mt19937 rng(3);
  for (int i = 0; i < 8; ++i) {
    const int n = 1 + int(rng() % 2), c = 1 + int(rng() % 40), h = 1 + int(rng() % 20),
              w = 1 + int(rng() % 20);
    const ref::Tensor in = random_tensor(rng, n, c, h, w);
    ref::Tensor want(n, c, (h - 1) / 2 + 1, (w - 1) / 2 + 1);
    ref::maxpool3x3s2(whole(in), whole(want));
    const DeviceTensor din = upload(in, Layout::kBlocked16, 1);
    const DeviceTensor dout = alloc(n, c, want.h, want.w, Layout::kBlocked16, 2);
    enqueue_maxpool(device(), din, dout);
    expect_close(download(dout, c).data, want.data, 0, 1e-6f,
                 "c=" + std::to_string(c) + " h=" + std::to_string(h) + " w=" + std::to_string(w));
  }
}

TEST(ResizeBilinear, MatchesReferenceBothConventions) {
  std::mt19937 rng(11);
  for (int i = 0; i < 10; ++i) {
    const int n = 1 + int(rng() % 2), c = 1 + int(rng() % 20);
    const int h = 1 + int(rng() % 15), w = 1 + int(rng() % 15);
    const int oh = 1 + int(rng() % 31), ow = 1 + int(rng() % 31);
    const bool ac = i % 2;
    const ref::Tensor in = random_tensor(rng, n, c, h, w);
    ref::Tensor want(n, c, oh, ow);
    ref::resize_bilinear(whole(in), ac, whole(want));
    const DeviceTensor din = upload(in, Layout::kBlocked16, 0);
    const DeviceTensor dout = alloc(n, c, oh, ow, Layout::kBlocked16, 1);
    enqueue_resize(device(), din, dout, ac);
    std::ostringstream what;
    what << "c=" << c << " " << w << "x" << h << " -> " << ow << "x" << oh
         << " align_corners=" << ac;
    expect_close(download(dout, c).data, want.data, 1e-5f, 1e-5f, what.str());
  }
}

TEST(PredictionHeads, MatchesReference) {
  std::mt19937 rng(21);
  for (int i = 0; i < 8; ++i) {
    const bool normals = i % 2, softplus = (i / 2) % 2;
    const std::optional<float> fn = i >= 4 ? std::optional<float>(100.f) : std::nullopt;
    const int n = 2, h = 1 + int(rng() % 17), w = 1 + int(rng() % 40);
    const int kc = head_channels(normals);
    const ref::Tensor raw = random_tensor(rng, n, kc, h, w);
    const std::vector<Intrinsics> k = {{80, 90, 30, 20}, {200, 180, 10, 40}};
    ref::Tensor want(n, kc, h, w);
    ref::heads(whole(raw), normals, fn, softplus, k, whole(want));
    std::vector<float> scale = {1.f, 1.f};
    if (fn)
      for (int s = 0; s < n; ++s) scale[s] = float(*fn / k[s].mean_focal());
    cl::Buffer dscale(device().context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, size_t(8),
                      scale.data());
    const DeviceTensor draw = upload(raw, Layout::kBlocked16, 1);
    const DeviceTensor dout = alloc(n, kc, h, w, Layout::kPlain, 0, 1, kc + 2);
    enqueue_heads(device(), draw, dscale, softplus, normals, dout);
    std::ostringstream what;
    what << "normals=" << normals << " softplus=" << softplus << " fn=" << fn.has_value() << " "
         << w << "x" << h;
    expect_close(download(dout, kc).data, want.data, 1e-6f, 1e-5f, what.str());
  }
}

// The four ways of reading pixels: RGB or luma, each as it comes or standardized per image.
std::vector<Architecture> input_conventions() {
  std::vector<Architecture> all;
  for (InputColour colour : {InputColour::kRgb, InputColour::kLuma})
    for (bool standardize : {false, true}) {
      Architecture arch;
      arch.input_colour = colour;
      if (standardize) arch.input_standardization = InputStandardization{0.46f, 0.225f};
      all.push_back(arch);
    }
  return all;
}

std::string input_convention_name(const Architecture& arch) {
  return std::string(arch.input_colour == InputColour::kLuma ? "luma" : "rgb") +
         (arch.input_standardization ? " standardized" : "");
}

TEST(InputConvert, MatchesReferenceAndZeroesPadding) {
  std::mt19937 rng(8);
  for (const Architecture& arch : input_conventions())
    for (int i = 0; i < 5; ++i) {
      // Up to 90 x 70: more pixels than the statistics kernel's work-group, in odd counts.
      const int n = 1 + int(rng() % 3), vw = 1 + int(rng() % 90), vh = 1 + int(rng() % 70);
      const int w = vw + int(rng() % 9), h = vh + int(rng() % 9);
      std::vector<uint8_t> rgb(size_t(n) * vw * vh * 3);
      for (auto& b : rgb) b = uint8_t(rng());
      ref::Tensor want(n, 3, h, w);
      ref::input_convert(rgb.data(), vw, vh, arch, whole(want));
      cl::Buffer drgb(device().context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, rgb.size(),
                      rgb.data());
      const DeviceTensor dout = alloc(n, 3, h, w, Layout::kPlain, 3);
      const ConvScratch scratch = make_conv_scratch(device(), {size_t(2) * n, 0});
      enqueue_input_convert(device(), drgb, vw, vh, arch, dout, scratch.input);
      expect_close(download(dout, 3).data, want.data, 1e-4f, 1e-4f,
                   input_convention_name(arch) + ", valid " + std::to_string(vw) + "x" +
                       std::to_string(vh) + " in " + std::to_string(w) + "x" + std::to_string(h));
    }
}

// The reference against the conventions' definitions: luma's weights in every channel; a
// standardized image at its target mean and spread whatever its exposure and contrast.
TEST(InputConvert, LumaAndStandardizationFollowTheirDefinitions) {
  std::mt19937 rng(9);
  const int w = 23, h = 17;
  std::vector<uint8_t> dim(size_t(w) * h * 3), bright(dim.size());
  for (size_t i = 0; i < dim.size(); ++i) {
    dim[i] = uint8_t(rng() % 100);
    bright[i] = uint8_t(2 * dim[i] + 30);  // twice the contrast, brighter: the same picture
  }
  Architecture luma;
  luma.input_colour = InputColour::kLuma;
  luma.input_mean = {0, 0, 0};
  luma.input_std = {1, 1, 1};
  ref::Tensor grey(1, 3, h, w);
  ref::input_convert(dim.data(), w, h, luma, whole(grey));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const uint8_t* p = &dim[(size_t(y) * w + x) * 3];
      const float want = (0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2]) / 255.f;
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(grey.at(0, c, y, x), want, 1e-6f);
    }

  Architecture standardized = luma;
  standardized.input_standardization = InputStandardization{0.46f, 0.225f};
  ref::Tensor a(1, 3, h, w), b(1, 3, h, w);
  ref::input_convert(dim.data(), w, h, standardized, whole(a));
  ref::input_convert(bright.data(), w, h, standardized, whole(b));
  double sum = 0, squares = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      ASSERT_NEAR(a.at(0, 0, y, x), b.at(0, 0, y, x), 1e-5f) << x << "," << y;
      sum += a.at(0, 0, y, x);
      squares += double(a.at(0, 0, y, x)) * a.at(0, 0, y, x);
    }
  const double mean = sum / (w * h);
  EXPECT_NEAR(mean, 0.46, 1e-5);
  EXPECT_NEAR(std::sqrt(squares / (w * h) - mean * mean), 0.225, 1e-5);

  // A flat image is not stretched into noise: it reads as the target mean.
  const std::vector<uint8_t> flat(dim.size(), 77);
  ref::input_convert(flat.data(), w, h, standardized, whole(a));
  EXPECT_NEAR(a.at(0, 1, 5, 5), 0.46f, 1e-6f);
}

TEST(SampleOutput, MatchesReference) {
  std::mt19937 rng(13);
  for (int i = 0; i < 12; ++i) {
    const int n = 2, c = 5, h = 2 + int(rng() % 30), w = 2 + int(rng() % 30);
    const int ow = 1 + int(rng() % 70), oh = 1 + int(rng() % 50);
    const float sx = 0.1f + float(rng() % 100) / 50.f, sy = 0.1f + float(rng() % 100) / 50.f;
    const bool normalize = i % 2, interleaved = i % 4 >= 2;
    const int c0 = normalize ? 2 : 0, channels = normalize ? 3 : 2;
    const ref::Tensor src = random_tensor(rng, n, c, h, w);
    std::vector<float> want(size_t(channels) * ow * oh);
    ref::sample_output(whole(src), 1, c0, channels, sx, sy, normalize, interleaved, ow, oh,
                       want.data());
    const DeviceTensor dsrc = upload(src, Layout::kPlain, 1);
    cl::Buffer dst(device().context(), CL_MEM_WRITE_ONLY, want.size() * 4);
    enqueue_sample_output(device(), dsrc, 1, c0, channels, sx, sy, normalize, interleaved, dst, ow,
                          oh);
    std::vector<float> got(want.size());
    device().queue().enqueueReadBuffer(dst, CL_TRUE, 0, got.size() * 4, got.data());
    std::ostringstream what;
    what << w << "x" << h << " -> " << ow << "x" << oh << " scale " << sx << "," << sy
         << " normalize=" << normalize << " interleaved=" << interleaved;
    expect_close(got, want, 1e-5f, 1e-4f, what.str());
  }
}

TEST(ClearHalo, ZeroesOnlyTheRing) {
  for (Layout layout : {Layout::kPlain, Layout::kBlocked16}) {
    const DeviceTensor t = alloc(2, 20, 5, 7, layout, 2, 0, 0, 3.f);
    std::vector<float> host(t.floats(), 3.f);
    device().queue().enqueueWriteBuffer(t.buffer, CL_TRUE, 0, host.size() * 4, host.data());
    enqueue_clear_halo(device(), t);
    device().queue().enqueueReadBuffer(t.buffer, CL_TRUE, 0, host.size() * 4, host.data());
    const size_t lanes = layout == Layout::kBlocked16 ? 16 : 1, pw = 11, ph = 9;
    for (size_t p = 0; p < size_t(t.n) * t.total; ++p)
      for (size_t y = 0; y < ph; ++y)
        for (size_t x = 0; x < pw; ++x) {
          const bool ring = y < 2 || y >= 7 || x < 2 || x >= 9;
          for (size_t l = 0; l < lanes; ++l)
            ASSERT_EQ(host[((p * ph + y) * pw + x) * lanes + l], ring ? 0.f : 3.f)
                << "plane " << p << " y " << y << " x " << x;
        }
  }
}

}  // namespace
}  // namespace camdepth::test
