#include "train/losses.h"

#include <cmath>

#include "engine/error.h"

namespace camdepth::train {

namespace F = torch::nn::functional;

namespace {

// Nearest sampling at block centres: a level pixel takes the ground truth at its centre, so
// no depth is averaged across an edge.
torch::Tensor downsample(const torch::Tensor& x, int stride) {
  if (stride == 1) return x;
  using torch::indexing::Slice;
  return x.index({Slice(), Slice(), Slice(stride / 2, torch::indexing::None, stride),
                  Slice(stride / 2, torch::indexing::None, stride)});
}

torch::Tensor masked_mean(const torch::Tensor& x, const torch::Tensor& mask) {
  return (x * mask).sum() / mask.sum().clamp_min(1);
}

}  // namespace

torch::Tensor scale_invariant_gradient(const torch::Tensor& xi, int h) {
  using torch::indexing::Slice;
  const int64_t H = xi.size(2), W = xi.size(3);
  const auto a = xi.index({Slice(), Slice(), Slice(0, H - h), Slice(0, W - h)});
  const auto right = xi.index({Slice(), Slice(), Slice(0, H - h), Slice(h, W)});
  const auto down = xi.index({Slice(), Slice(), Slice(h, H), Slice(0, W - h)});
  const auto gx = (right - a) / ((right + a).abs() + 1e-6);
  const auto gy = (down - a) / ((down + a).abs() + 1e-6);
  return torch::cat({gx, gy}, 1);
}

std::pair<torch::Tensor, torch::Tensor> normals_from_depth(const torch::Tensor& z,
                                                           const std::vector<Intrinsics>& k,
                                                           int stride) {
  using torch::indexing::Slice;
  const int64_t n = z.size(0), h = z.size(2), w = z.size(3);
  const auto xs = (torch::arange(w, torch::kFloat32) + 0.5) * stride;
  const auto ys = (torch::arange(h, torch::kFloat32) + 0.5) * stride;
  std::vector<torch::Tensor> points;
  for (int64_t i = 0; i < n; ++i) {
    const auto zi = z[i][0];
    const auto X = ((xs - float(k[i].cx)) / float(k[i].fx)).view({1, w}) * zi;
    const auto Y = ((ys - float(k[i].cy)) / float(k[i].fy)).view({h, 1}) * zi;
    points.push_back(torch::stack({X, Y, zi}));
  }
  const auto P = torch::stack(points);  // [n, 3, h, w]
  const auto dx = P.index({Slice(), Slice(), Slice(1, h - 1), Slice(2, w)}) -
                  P.index({Slice(), Slice(), Slice(1, h - 1), Slice(0, w - 2)});
  const auto dy = P.index({Slice(), Slice(), Slice(2, h), Slice(1, w - 1)}) -
                  P.index({Slice(), Slice(), Slice(0, h - 2), Slice(1, w - 1)});
  // dy x dx faces the camera (a fronto-parallel plane gives (0, 0, -1)).
  auto normal = torch::cross(dy, dx, 1);
  normal = normal / normal.norm(2, 1, true).clamp_min(1e-12);
  auto valid = torch::ones({n, 1, h - 2, w - 2}, torch::kBool);
  const auto zc = z.index({Slice(), Slice(), Slice(1, h - 1), Slice(1, w - 1)});
  for (auto [ys_, xs_] : {std::pair{Slice(1, h - 1), Slice(0, w - 2)},
                          {Slice(1, h - 1), Slice(2, w)},
                          {Slice(0, h - 2), Slice(1, w - 1)},
                          {Slice(2, h), Slice(1, w - 1)}}) {
    const auto zn = z.index({Slice(), Slice(), ys_, xs_});
    // Neighbours across a depth edge would give a normal of no surface.
    valid = valid & (zn > 0) & ((zn - zc).abs() < 0.1 * zc * stride);
  }
  valid = valid & (zc > 0);
  return {F::pad(normal, F::PadFuncOptions({1, 1, 1, 1})),
          F::pad(valid.to(torch::kFloat32), F::PadFuncOptions({1, 1, 1, 1}))};
}

LossTerms compute_loss(const Graph& g, const std::vector<torch::Tensor>& outputs,
                       const torch::Tensor& depth, const std::vector<Intrinsics>& k,
                       const LossWeights& w) {
  const Architecture& a = g.arch;
  const int64_t n = depth.size(0);
  // Targets in the network's domain: with focal normalization it predicts f/f_n * xi.
  torch::Tensor target_scale = torch::ones({n, 1, 1, 1});
  if (a.focal_normalization)
    for (int64_t i = 0; i < n; ++i)
      target_scale[i] = float(k[i].mean_focal() / *a.focal_normalization);
  LossTerms terms;
  terms.total = torch::zeros({});
  for (int level = 1; level <= a.levels(); ++level) {
    int head = -1;
    for (size_t t = 0; t < g.tensors.size(); ++t)
      if (g.tensors[t].name == "decoder.level" + std::to_string(level) + ".head") head = int(t);
    if (head < 0 || !outputs[head].defined())
      fail(ErrorKind::kInvalidArgument, "no head output for level " + std::to_string(level));
    // The network's activations are channels-last (train/torch_ops.cpp); the loss's many
    // element-wise ops run on plain NCHW tensors at full speed, beside the NCHW targets.
    const torch::Tensor raw = outputs[head].contiguous();
    const int stride = 1 << level;
    const torch::Tensor z = downsample(depth, stride);
    const torch::Tensor valid = (z > 0).to(torch::kFloat32);
    const torch::Tensor xi_t =
        torch::where(z > 0, 1.0 / z.clamp_min(1e-6), torch::zeros_like(z)) * target_scale;
    torch::Tensor xi = raw.narrow(1, 0, 1);
    if (a.inverse_depth_softplus) xi = F::softplus(xi, F::SoftplusFuncOptions().threshold(20));
    const torch::Tensor err = (xi - xi_t).abs();
    const torch::Tensor l_d =
        w.depth_loss == DepthLoss::kLog
            ? masked_mean((xi.clamp_min(1e-6).log() - xi_t.clamp_min(1e-6).log()).abs(), valid)
            : masked_mean(err, valid);

    torch::Tensor l_g = torch::zeros({});
    for (int h : {1, 2, 4, 8, 16}) {
      if (h >= z.size(2) || h >= z.size(3)) break;
      const auto gp = scale_invariant_gradient(xi, h), gt = scale_invariant_gradient(xi_t, h);
      using torch::indexing::Slice;
      const int64_t H = z.size(2), W = z.size(3);
      const auto m = valid.index({Slice(), Slice(), Slice(0, H - h), Slice(0, W - h)}) *
                     valid.index({Slice(), Slice(), Slice(0, H - h), Slice(h, W)}) *
                     valid.index({Slice(), Slice(), Slice(h, H), Slice(0, W - h)});
      l_g = l_g + masked_mean(((gp - gt).pow(2).sum(1, true) + 1e-12).sqrt(), m);
    }

    const torch::Tensor c = torch::sigmoid(raw.narrow(1, 1, 1));
    const torch::Tensor c_t = torch::exp(-w.confidence_scale * err).detach();
    const torch::Tensor l_c = masked_mean((c - c_t).abs(), valid);

    torch::Tensor l_n = torch::zeros({});
    // Normals need a 3x3 neighbourhood: a level of one or two pixels in a side has none.
    if (a.predictions[level - 1].normals && z.size(2) >= 3 && z.size(3) >= 3) {
      std::vector<Intrinsics> kk = k;
      const auto [n_t, n_valid] = normals_from_depth(z, kk, stride);
      const torch::Tensor nr = raw.narrow(1, 2, 3);
      const torch::Tensor np = nr / nr.norm(2, 1, true).clamp_min(1e-12);
      l_n = masked_mean(((np - n_t).pow(2).sum(1, true) + 1e-12).sqrt(), n_valid);
    }
    const double lw = std::pow(w.level_decay, level);
    terms.total = terms.total +
                  lw * (w.depth * l_d + w.gradient * l_g + w.confidence * l_c + w.normals * l_n);
    terms.depth += lw * l_d.item<double>();
    terms.gradient += lw * l_g.item<double>();
    terms.confidence += lw * l_c.item<double>();
    terms.normals += lw * l_n.item<double>();
  }
  return terms;
}

}  // namespace camdepth::train
