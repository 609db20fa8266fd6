#include "train/torch_ops.h"

#include <array>
#include <utility>

#include "engine/error.h"
#include "engine/reference_ops.h"

namespace camdepth::train {

namespace F = torch::nn::functional;

torch::Tensor activate(const torch::Tensor& x, Activation a, float slope) {
  switch (a) {
    case Activation::kNone:
      return x;
    case Activation::kRelu:
      return torch::relu(x);
    case Activation::kLeakyRelu:
      return F::leaky_relu(x, F::LeakyReLUFuncOptions().negative_slope(slope));
    case Activation::kElu:
      return torch::elu(x);
    case Activation::kRelu6:
      // hardtanh is libtorch's own ReLU6; clamp's backward builds two masks and a where (a
      // tenth of a FastDepth U-Net training step went to it).
      return torch::hardtanh(x, 0, 6);
  }
  return x;
}

// ref::depth_heads in torch (networks that predict metric depth only).
torch::Tensor depth_heads(const torch::Tensor& depth, const torch::Tensor& depth_scale,
                          const std::vector<Intrinsics>& k) {
  using torch::indexing::Slice;
  const int64_t n = depth.size(0), h = depth.size(2), w = depth.size(3);
  const auto z = depth.clamp_min(ref::kMinDepthHeadsInput) / depth_scale.view({-1, 1, 1, 1});
  const auto fx = torch::tensor(std::vector<float>(n)), fy = fx.clone(), cx = fx.clone(),
             cy = fx.clone();
  for (int64_t i = 0; i < n; ++i) {
    fx[i] = float(k[i].fx);
    fy[i] = float(k[i].fy);
    cx[i] = float(k[i].cx);
    cy[i] = float(k[i].cy);
  }
  const auto xs = (torch::arange(w, torch::kFloat32) + 0.5).view({1, 1, 1, w});
  const auto ys = (torch::arange(h, torch::kFloat32) + 0.5).view({1, 1, h, 1});
  const auto X = (xs - cx.view({-1, 1, 1, 1})) / fx.view({-1, 1, 1, 1}) * z;
  const auto Y = (ys - cy.view({-1, 1, 1, 1})) / fy.view({-1, 1, 1, 1}) * z;
  // Clamped neighbours: replicate one pixel, then central differences.
  const auto P =
      F::pad(torch::cat({X, Y, z}, 1), F::PadFuncOptions({1, 1, 1, 1}).mode(torch::kReplicate));
  const auto dx = P.index({Slice(), Slice(), Slice(1, h + 1), Slice(2, w + 2)}) -
                  P.index({Slice(), Slice(), Slice(1, h + 1), Slice(0, w)});
  const auto dy = P.index({Slice(), Slice(), Slice(2, h + 2), Slice(1, w + 1)}) -
                  P.index({Slice(), Slice(), Slice(0, h), Slice(1, w + 1)});
  auto normal = torch::cross(dy, dx, 1);
  normal = normal / normal.norm(2, 1, true).clamp_min(1e-12);
  const auto L = F::pad(z.log(), F::PadFuncOptions({1, 1, 1, 1}).mode(torch::kReplicate));
  const auto gx = L.index({Slice(), Slice(), Slice(1, h + 1), Slice(2, w + 2)}) -
                  L.index({Slice(), Slice(), Slice(1, h + 1), Slice(0, w)});
  const auto gy = L.index({Slice(), Slice(), Slice(2, h + 2), Slice(1, w + 1)}) -
                  L.index({Slice(), Slice(), Slice(0, h), Slice(1, w + 1)});
  const auto valid = (depth > ref::kMinDepthHeadsInput).to(torch::kFloat32);
  const auto conf =
      torch::exp(-ref::kDepthHeadsEdgeSharpness * 0.5 * (gx * gx + gy * gy).sqrt()) * valid;
  return torch::cat({valid / z, conf, normal}, 1);
}

torch::Tensor camconv_maps(const std::vector<Intrinsics>& k, int full_w, int full_h, int h, int w) {
  ref::Tensor t(int(k.size()), 6, h, w);
  ref::camconv_maps(k, full_w, full_h, ref::whole(t));
  return torch::from_blob(t.data.data(), {t.n, 6, h, w}, torch::kFloat32).clone();
}

torch::Tensor activate_heads(const torch::Tensor& raw, bool normals, bool softplus,
                             const torch::Tensor& depth_scale) {
  torch::Tensor xi = raw.narrow(1, 0, 1);
  if (softplus) xi = F::softplus(xi, F::SoftplusFuncOptions().threshold(20));
  xi = xi * depth_scale.view({-1, 1, 1, 1});
  const torch::Tensor conf = torch::sigmoid(raw.narrow(1, 1, 1));
  if (!normals) return torch::cat({xi, conf}, 1);
  const torch::Tensor n = raw.narrow(1, 2, 3);
  const torch::Tensor len = n.norm(2, 1, true).clamp_min(1e-12);
  return torch::cat({xi, conf, n / len}, 1);
}

namespace {

const torch::Tensor& param(const TorchOpArgs& a, const std::string& suffix) {
  return a.params.at(a.node.name + suffix);
}

torch::Tensor padded(const torch::Tensor& x, const Padding& p) {
  return F::pad(x, F::PadFuncOptions({p.left, p.right, p.top, p.bottom}));
}

// oneDNN convolves channels-last activations three times faster than NCHW ones here, backward
// included (a 66->32 3x3 convolution at 128x96, batch 4: 4.8 + 23.7 ms against 26.6 + 70.0),
// and its outputs stay channels-last, so the layout carries from one layer to the next; a
// training step of the FastDepth U-Net took 0.72 of its NCHW time (docs/PERFORMANCE.md).
torch::Tensor channels_last(const torch::Tensor& x) {
  return x.contiguous(torch::MemoryFormat::ChannelsLast);
}

torch::Tensor input_convert(const TorchOpArgs& a) {
  const Architecture& arch = a.graph.arch;
  torch::Tensor x = a.rgb.permute({0, 3, 1, 2}).to(torch::kFloat32) / 255.0;
  if (arch.input_colour == InputColour::kLuma) {
    const torch::Tensor weights =
        torch::tensor({kLumaWeights[0], kLumaWeights[1], kLumaWeights[2]}).view({1, 3, 1, 1});
    x = (x * weights).sum(1, true).expand({-1, 3, -1, -1});
  }
  if (const auto& z = arch.input_standardization) {
    // Statistics of the values the network reads: one channel of a luma image, all three of RGB.
    const torch::Tensor values = arch.input_colour == InputColour::kLuma ? x.narrow(1, 0, 1) : x;
    const torch::Tensor image_mean = values.mean({1, 2, 3}, true);
    const torch::Tensor spread = (values - image_mean)
                                     .square()
                                     .mean({1, 2, 3}, true)
                                     .sqrt()
                                     .clamp_min(kMinStandardizedSpread);
    x = (x - image_mean) * (z->std / spread) + z->mean;
  }
  const torch::Tensor mean =
      torch::tensor({arch.input_mean[0], arch.input_mean[1], arch.input_mean[2]})
          .view({1, 3, 1, 1});
  const torch::Tensor stdv =
      torch::tensor({arch.input_std[0], arch.input_std[1], arch.input_std[2]}).view({1, 3, 1, 1});
  x = (x - mean) / stdv;
  return F::pad(x, F::PadFuncOptions({0, a.graph.w - x.size(3), 0, a.graph.h - x.size(2)}));
}

// The convolution, its bias or folded batch norm, the residual, the activation.
torch::Tensor conv(const TorchOpArgs& a) {
  const Node& nd = a.node;
  const Padding& p = nd.padding;
  const torch::Tensor in = channels_last(p.symmetric() ? a.input : padded(a.input, p));
  const int64_t pad = p.symmetric() ? nd.pad : 0;
  torch::Tensor y;
  if (nd.bn_name.empty()) {
    y = torch::conv2d(in, param(a, ".weight"), param(a, ".bias"), nd.stride, pad);
  } else {
    const std::string& b = nd.bn_name;
    y = torch::batch_norm(torch::conv2d(in, param(a, ".weight"), {}, nd.stride, pad),
                          a.params.at(b + ".weight"), a.params.at(b + ".bias"),
                          a.params.at(b + ".running_mean"), a.params.at(b + ".running_var"),
                          a.batch_statistics, 0.1, a.graph.arch.encoder.bn_eps, false);
  }
  if (a.residual.defined()) y = y + a.residual;
  return activate(y, nd.activation, nd.slope);
}

torch::Tensor deconv(const TorchOpArgs& a) {
  return activate(
      torch::conv_transpose2d(channels_last(a.input), param(a, ".weight"), param(a, ".bias"), 2, 1),
      a.node.activation, a.node.slope);
}

torch::Tensor depthwise(const TorchOpArgs& a) {
  const Node& nd = a.node;
  const std::vector<int64_t> stride{nd.stride, nd.stride}, one{1, 1};
  // Symmetric padding inside the convolution: a separate pad is one more copy each way.
  const bool inside = nd.padding.symmetric();
  const std::vector<int64_t> pad(2, inside ? nd.padding.top : 0);
  const torch::Tensor in = channels_last(inside ? a.input : padded(a.input, nd.padding));
  return activate(
      torch::conv2d(in, param(a, ".weight"), param(a, ".bias"), stride, pad, one, int64_t(nd.cin)),
      nd.activation, nd.slope);
}

torch::Tensor maxpool(const TorchOpArgs& a) { return torch::max_pool2d(a.input, 3, 2, 1); }

std::vector<int64_t> output_size(const TorchOpArgs& a) {
  const TensorDef& o = a.graph.tensors[a.node.output.tensor];
  return {o.h, o.w};
}

torch::Tensor resize(const TorchOpArgs& a) {
  return F::interpolate(a.input, F::InterpolateFuncOptions()
                                     .size(output_size(a))
                                     .mode(torch::kBilinear)
                                     .align_corners(a.node.align_corners));
}

torch::Tensor upsample(const TorchOpArgs& a) {
  const torch::Tensor y = F::interpolate(
      a.input, F::InterpolateFuncOptions().size(output_size(a)).mode(torch::kNearest));
  return a.residual.defined() ? y + a.residual : y;
}

torch::Tensor cam_maps(const TorchOpArgs& a) {
  const TensorDef& o = a.graph.tensors[a.node.output.tensor];
  return camconv_maps(a.k, a.graph.w, a.graph.h, o.h, o.w);
}

torch::Tensor heads(const TorchOpArgs& a) {
  return activate_heads(a.input, a.node.normals, a.graph.arch.inverse_depth_softplus,
                        a.depth_scale);
}

torch::Tensor metric_depth_heads(const TorchOpArgs& a) {
  return depth_heads(a.input, a.depth_scale, a.k);
}

}  // namespace

TorchForm torch_form(OpKind kind) {
  static const std::array<std::pair<OpKind, TorchForm>, 10> kForms{{
      {OpKind::kInputConvert, input_convert},
      {OpKind::kConv, conv},
      {OpKind::kDeconv, deconv},
      {OpKind::kMaxPool, maxpool},
      {OpKind::kResize, resize},
      {OpKind::kCamMaps, cam_maps},
      {OpKind::kHeads, heads},
      {OpKind::kDepthwise, depthwise},
      {OpKind::kUpsample, upsample},
      {OpKind::kDepthHeads, metric_depth_heads},
  }};
  for (const auto& [k, form] : kForms)
    if (k == kind) return form;
  fail(ErrorKind::kInvalidModel,
       "no torch form is registered for op kind " + std::to_string(int(kind)));
}

}  // namespace camdepth::train
