#include "train/torch_net.h"

#include "engine/error.h"
#include "engine/reference_ops.h"

namespace camdepth::train {

namespace F = torch::nn::functional;

torch::Tensor to_tensor(const StoredTensor& t) {
  std::vector<int64_t> shape(t.shape.begin(), t.shape.end());
  return torch::from_blob(const_cast<float*>(t.values.data()), shape, torch::kFloat32).clone();
}

TorchNet::TorchNet(const Model& m) : model_(m) {
  for (const auto& [name, t] : m.tensors) {
    torch::Tensor v = to_tensor(t);
    if (name.find("running_") == std::string::npos) v.set_requires_grad(true);
    params_[name] = v;
  }
  model_.tensors.clear();
}

std::vector<torch::Tensor> TorchNet::trainable() const {
  std::vector<torch::Tensor> out;
  for (const auto& [name, t] : params_)
    if (t.requires_grad()) out.push_back(t);
  return out;
}

Model TorchNet::to_model() const {
  Model m = model_;
  for (const auto& [name, t] : params_) {
    const torch::Tensor c = t.detach().contiguous().to(torch::kFloat32);
    StoredTensor s;
    for (int64_t d : c.sizes()) s.shape.push_back(int(d));
    s.values.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
    m.tensors[name] = std::move(s);
  }
  return m;
}

namespace {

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
      return torch::clamp(x, 0, 6);
  }
  return x;
}

}  // namespace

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

namespace {

torch::Tensor camconv_maps(const std::vector<Intrinsics>& k, int full_w, int full_h, int h, int w) {
  ref::Tensor t(int(k.size()), 6, h, w);
  ref::camconv_maps(k, full_w, full_h, ref::whole(t));
  return torch::from_blob(t.data.data(), {t.n, 6, h, w}, torch::kFloat32).clone();
}

}  // namespace

torch::Tensor TorchNet::conv(const Node& nd, const torch::Tensor& x) {
  const torch::Tensor& w = params_.at(nd.name + ".weight");
  if (nd.kind == OpKind::kDepthwise) {
    const Padding& p = nd.padding;
    const auto padded = F::pad(x, F::PadFuncOptions({p.left, p.right, p.top, p.bottom}));
    const std::vector<int64_t> stride{nd.stride, nd.stride}, zero{0, 0}, one{1, 1};
    return torch::conv2d(padded, w, params_.at(nd.name + ".bias"), stride, zero, one,
                         int64_t(nd.cin));
  }
  if (nd.kind == OpKind::kDeconv)
    return torch::conv_transpose2d(x, w, params_.at(nd.name + ".bias"), 2, 1);
  const Padding& p = nd.padding;
  const torch::Tensor in =
      p.symmetric() ? x : F::pad(x, F::PadFuncOptions({p.left, p.right, p.top, p.bottom}));
  const int64_t pad = p.symmetric() ? nd.pad : 0;
  if (nd.bn_name.empty())
    return torch::conv2d(in, w, params_.at(nd.name + ".bias"), nd.stride, pad);
  const torch::Tensor y = torch::conv2d(in, w, {}, nd.stride, pad);
  const std::string& b = nd.bn_name;
  return torch::batch_norm(y, params_.at(b + ".weight"), params_.at(b + ".bias"),
                           params_.at(b + ".running_mean"), params_.at(b + ".running_var"),
                           training_ && !frozen_bn_, 0.1, model_.arch.encoder.bn_eps, false);
}

std::vector<torch::Tensor> TorchNet::forward(const Graph& g, const torch::Tensor& rgb,
                                             const std::vector<Intrinsics>& k) {
  std::vector<std::vector<torch::Tensor>> seg(g.tensors.size());
  for (size_t t = 0; t < g.tensors.size(); ++t) seg[t].resize(g.tensors[t].segments.size());
  auto read = [&](View v) {
    if (v.segment >= 0) return seg[v.tensor][v.segment];
    return seg[v.tensor].size() == 1 ? seg[v.tensor][0] : torch::cat(seg[v.tensor], 1);
  };
  const Architecture& a = g.arch;
  torch::Tensor depth_scale = torch::ones({g.n});
  if (a.focal_normalization)
    for (int i = 0; i < g.n; ++i)
      depth_scale[i] = float(*a.focal_normalization / k[i].mean_focal());
  for (const Node& nd : g.nodes) {
    torch::Tensor out;
    switch (nd.kind) {
      case OpKind::kInputConvert: {
        const torch::Tensor mean =
            torch::tensor({a.input_mean[0], a.input_mean[1], a.input_mean[2]}).view({1, 3, 1, 1});
        const torch::Tensor stdv =
            torch::tensor({a.input_std[0], a.input_std[1], a.input_std[2]}).view({1, 3, 1, 1});
        const torch::Tensor x =
            (rgb.permute({0, 3, 1, 2}).to(torch::kFloat32) / 255.0 - mean) / stdv;
        out = F::pad(x, F::PadFuncOptions({0, g.w - x.size(3), 0, g.h - x.size(2)}));
        break;
      }
      case OpKind::kConv: {
        out = conv(nd, read(nd.input));
        if (nd.residual.tensor >= 0) out = out + read(nd.residual);
        out = activate(out, nd.activation, nd.slope);
        break;
      }
      case OpKind::kDeconv:
        out = activate(conv(nd, read(nd.input)), nd.activation, nd.slope);
        break;
      case OpKind::kMaxPool:
        out = torch::max_pool2d(read(nd.input), 3, 2, 1);
        break;
      case OpKind::kResize: {
        const TensorDef& o = g.tensors[nd.output.tensor];
        out = F::interpolate(read(nd.input), F::InterpolateFuncOptions()
                                                 .size(std::vector<int64_t>{o.h, o.w})
                                                 .mode(torch::kBilinear)
                                                 .align_corners(nd.align_corners));
        break;
      }
      case OpKind::kCamMaps: {
        const TensorDef& o = g.tensors[nd.output.tensor];
        out = camconv_maps(k, g.w, g.h, o.h, o.w);
        break;
      }
      case OpKind::kHeads:
        out = activate_heads(read(nd.input), nd.normals, a.inverse_depth_softplus, depth_scale);
        break;
      case OpKind::kDepthwise:
        out = activate(conv(nd, read(nd.input)), nd.activation, nd.slope);
        break;
      case OpKind::kUpsample: {
        const TensorDef& o = g.tensors[nd.output.tensor];
        out = F::interpolate(
            read(nd.input),
            F::InterpolateFuncOptions().size(std::vector<int64_t>{o.h, o.w}).mode(torch::kNearest));
        if (nd.residual.tensor >= 0) out = out + read(nd.residual);
        break;
      }
      case OpKind::kDepthHeads:
        out = depth_heads(read(nd.input), depth_scale, k);
        break;
    }
    seg[nd.output.tensor][nd.output.segment] = out;
  }
  std::vector<torch::Tensor> whole(g.tensors.size());
  for (size_t t = 0; t < g.tensors.size(); ++t) {
    bool complete = true;
    for (const auto& s : seg[t]) complete &= s.defined();
    if (complete) whole[t] = read({int(t), -1});
  }
  return whole;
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

}  // namespace camdepth::train
