#include "bench/torch_runner.h"

#include <stdexcept>
#include <tuple>

#include "engine/ops/op.h"
#include "train/torch_net.h"
#include "train/torch_ops.h"

namespace camdepth::bench {

namespace F = torch::nn::functional;

std::string layout_name(TorchLayout layout) {
  switch (layout) {
    case TorchLayout::kNchw:
      return "NCHW";
    case TorchLayout::kChannelsLast:
      return "channels-last";
    case TorchLayout::kBlocked:
      return "oneDNN blocked";
  }
  return "?";
}

namespace {

class EagerRunner : public TorchRunner {
 public:
  EagerRunner(const Graph& g, const Model& m, const std::vector<Intrinsics>& k)
      : graph_(g), net_(m), k_(k) {
    net_.train(false);
  }
  torch::Tensor run(const torch::Tensor& rgb) override {
    return net_.forward(graph_, rgb, k_)[graph_.depth_output].narrow(1, 0, 2);
  }

 private:
  Graph graph_;
  train::TorchNet net_;
  std::vector<Intrinsics> k_;
};

struct TorchConv {
  torch::Tensor weight, bias;  // weight in the runner's layout (reordered for oneDNN blocked)
};

class TunedRunner : public TorchRunner {
 public:
  TunedRunner(const Graph& g, const Model& m, const std::vector<Intrinsics>& k, TorchLayout layout)
      : graph_(g), layout_(layout), k_(k), depth_scale_(torch::ones({g.n})) {
    const Architecture& a = g.arch;
    for (const auto& [name, cw] : m.folded()) convs_[name] = prepare_conv(name, cw);
    for (size_t i = 0; i < g.nodes.size(); ++i)
      if (g.nodes[i].kind == OpKind::kCamMaps) cam_maps_[i] = camconv_maps(k, g.nodes[i]);
    if (a.focal_normalization)
      for (int i = 0; i < g.n; ++i)
        depth_scale_[i] = float(*a.focal_normalization / k[i].mean_focal());
  }

  torch::Tensor run(const torch::Tensor& rgb) override {
    std::vector<std::vector<torch::Tensor>> seg(graph_.tensors.size());
    for (size_t t = 0; t < seg.size(); ++t) seg[t].resize(graph_.tensors[t].segments.size());
    auto read = [&](View v) {
      if (v.segment >= 0) return seg[v.tensor][v.segment];
      if (seg[v.tensor].size() == 1) return seg[v.tensor][0];
      // oneDNN tensors have no concatenation in libtorch: concatenate dense.
      std::vector<torch::Tensor> parts;
      for (const auto& s : seg[v.tensor]) parts.push_back(dense(s));
      return torch::cat(parts, 1);
    };
    for (size_t i = 0; i < graph_.nodes.size(); ++i) {
      const Node& nd = graph_.nodes[i];
      torch::Tensor out;
      if (nd.kind == OpKind::kDeconv) {
        out = activate_(compute(deconv(nd, compute(read(nd.input)))), nd);
      } else if (op_def(nd.kind).has_weights()) {
        out = conv(nd, compute(read(nd.input)));
        if (nd.residual.tensor >= 0) out.add_(compute(read(nd.residual)));
        out = activate_(out, nd);
      } else if (nd.kind == OpKind::kCamMaps) {
        out = cam_maps_.at(i);  // they depend on the camera only: made once, as the engine may
      } else {
        // Everything else as the trainer computes it, on dense tensors.
        const train::TorchOpArgs args{
            graph_,
            nd,
            nd.input.tensor >= 0 ? dense(read(nd.input)) : torch::Tensor(),
            nd.residual.tensor >= 0 ? dense(read(nd.residual)) : torch::Tensor(),
            no_params_,
            rgb,
            k_,
            depth_scale_};
        out = compute(train::torch_form(nd.kind)(args));
      }
      seg[nd.output.tensor][nd.output.segment] = out;
    }
    return dense(read({graph_.depth_output, -1})).narrow(1, 0, 2).contiguous();
  }

 private:
  TorchConv prepare_conv(const std::string& name, const ConvWeights& cw) {
    const Node* node = nullptr;
    for (const Node& nd : graph_.nodes)
      if (nd.name == name && has_weights(nd.kind)) node = &nd;
    if (!node) throw std::logic_error("no node for weights " + name);
    const int64_t k = node->kind == OpKind::kDeconv ? 4 : node->kernel;
    const int64_t groups = node->kind == OpKind::kDepthwise ? node->cin : 1;
    const std::vector<int64_t> shape =
        node->kind == OpKind::kDeconv ? std::vector<int64_t>{node->cin, node->cout, k, k}
                                      : std::vector<int64_t>{node->cout, node->cin / groups, k, k};
    TorchConv c;
    c.weight = torch::from_blob(const_cast<float*>(cw.weight.data()), shape).clone();
    c.bias = torch::from_blob(const_cast<float*>(cw.bias.data()), {node->cout}).clone();
    int pad = node->padding.symmetric() ? node->pad : 0, stride = node->stride;
    if (node->kind == OpKind::kDeconv) {
      std::tie(c.weight, c.bias) = phase_weights(c.weight, c.bias);
      pad = stride = 1;
    }
    if (layout_ == TorchLayout::kChannelsLast)
      c.weight = c.weight.contiguous(torch::MemoryFormat::ChannelsLast);
    if (layout_ == TorchLayout::kBlocked)
      c.weight = torch::mkldnn_reorder_conv2d_weight(c.weight.to_mkldnn(), {pad, pad},
                                                     {stride, stride}, {1, 1}, groups);
    return c;
  }

  // Deconvolution weights [cin][cout][4][4] -> 3x3 convolution weights [cout * 4][cin][3][3]:
  // output phase (a, b) at offset (dy, dx) of the 3x3 window uses tap
  // (1 + a - 2 dy, 1 + b - 2 dx) where that lies inside the 4x4 kernel. Channel co * 4 +
  // a * 2 + b is what pixel_shuffle puts at output pixel (2y + a, 2x + b).
  static std::pair<torch::Tensor, torch::Tensor> phase_weights(const torch::Tensor& w,
                                                               const torch::Tensor& bias) {
    const int64_t cin = w.size(0), cout = w.size(1);
    torch::Tensor k = torch::zeros({cout * 4, cin, 3, 3});
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int ky = 1 + a - 2 * dy, kx = 1 + b - 2 * dx;
            if (ky < 0 || ky > 3 || kx < 0 || kx > 3) continue;
            using torch::indexing::Slice;
            k.index_put_({Slice(a * 2 + b, torch::indexing::None, 4), Slice(), dy + 1, dx + 1},
                         w.index({Slice(), Slice(), ky, kx}).t());
          }
    return {k, bias.repeat_interleave(4)};
  }

  torch::Tensor camconv_maps(const std::vector<Intrinsics>& k, const Node& nd) const {
    const TensorDef& o = graph_.tensors[nd.output.tensor];
    return dense(train::camconv_maps(k, graph_.w, graph_.h, o.h, o.w));
  }

  // A 4x4 stride-2 up-convolution as one 3x3 convolution with four outputs per channel (one
  // per output phase) and a pixel shuffle: libtorch's own conv_transpose2d does not use
  // oneDNN here and runs at a few GFLOP/s.
  torch::Tensor deconv(const Node& nd, const torch::Tensor& x) const {
    const TorchConv& c = convs_.at(nd.name);
    const torch::Tensor y =
        x.is_mkldnn() ? torch::mkldnn_convolution(x, c.weight, c.bias, {1, 1}, {1, 1}, {1, 1}, 1)
                      : torch::conv2d(x, c.weight, c.bias, 1, 1);
    return torch::pixel_shuffle(dense(y), 2);
  }

  // Depthwise convolutions run grouped; with unequal sides the padding is explicit.
  torch::Tensor conv(const Node& nd, torch::Tensor x) const {
    const TorchConv& c = convs_.at(nd.name);
    const bool depthwise = nd.kind == OpKind::kDepthwise;
    const int64_t groups = depthwise ? nd.cin : 1;
    const Padding& p = nd.padding;
    int64_t pad = nd.pad;
    if (!p.symmetric()) {
      x = compute(F::pad(dense(x), F::PadFuncOptions({p.left, p.right, p.top, p.bottom})));
      pad = 0;
    }
    if (x.is_mkldnn())
      return torch::mkldnn_convolution(x, c.weight, c.bias, {pad, pad}, {nd.stride, nd.stride},
                                       {1, 1}, groups);
    const std::vector<int64_t> stride{nd.stride, nd.stride}, padding{pad, pad}, one{1, 1};
    return torch::conv2d(x, c.weight, c.bias, stride, padding, one, groups);
  }

  // In place where the layout allows it; oneDNN tensors have only ReLU in libtorch.
  torch::Tensor activate_(torch::Tensor x, const Node& nd) const {
    switch (nd.activation) {
      case Activation::kNone:
        return x;
      case Activation::kRelu:
        return x.relu_();
      case Activation::kLeakyRelu:
        return compute(F::leaky_relu(
            dense(x), F::LeakyReLUFuncOptions().negative_slope(nd.slope).inplace(!x.is_mkldnn())));
      case Activation::kElu:
        return compute(F::elu(dense(x), F::ELUFuncOptions().inplace(!x.is_mkldnn())));
      case Activation::kRelu6:
        return compute(F::hardtanh(dense(x), F::HardtanhFuncOptions().min_val(0).max_val(6)));
    }
    return x;
  }

  // The layout convolutions run in, and a dense one for the ops oneDNN tensors lack.
  torch::Tensor compute(const torch::Tensor& x) const {
    if (layout_ == TorchLayout::kBlocked) return x.is_mkldnn() ? x : x.contiguous().to_mkldnn();
    if (layout_ == TorchLayout::kChannelsLast)
      return x.contiguous(torch::MemoryFormat::ChannelsLast);
    return x;
  }
  torch::Tensor dense(const torch::Tensor& x) const {
    const torch::Tensor d = x.is_mkldnn() ? x.to_dense() : x;
    if (layout_ == TorchLayout::kChannelsLast)
      return d.contiguous(torch::MemoryFormat::ChannelsLast);
    return d;
  }

  Graph graph_;
  TorchLayout layout_;
  std::vector<Intrinsics> k_;
  std::map<std::string, TorchConv> convs_;
  std::map<size_t, torch::Tensor> cam_maps_;
  torch::Tensor depth_scale_;
  const std::map<std::string, torch::Tensor> no_params_;  // the generic ops have none
};

}  // namespace

std::unique_ptr<TorchRunner> make_eager_runner(const Graph& g, const Model& m,
                                               const std::vector<Intrinsics>& k) {
  return std::make_unique<EagerRunner>(g, m, k);
}

std::unique_ptr<TorchRunner> make_tuned_runner(const Graph& g, const Model& m,
                                               const std::vector<Intrinsics>& k,
                                               TorchLayout layout) {
  return std::make_unique<TunedRunner>(g, m, k, layout);
}

}  // namespace camdepth::bench
