#include "engine/reference_executor.h"

namespace camdepth {
namespace {

ref::ConstSlice read_view(const std::vector<ref::Tensor>& t, const Graph& g, View v) {
  const TensorDef& d = g.tensors[v.tensor];
  if (v.segment < 0) return ref::whole(t[v.tensor]);
  const Segment& s = d.segments[v.segment];
  return {&t[v.tensor], s.logical_offset, s.channels};
}

ref::Slice write_view(std::vector<ref::Tensor>& t, const Graph& g, View v) {
  const Segment& s = g.tensors[v.tensor].segments[v.segment];
  return {&t[v.tensor], s.logical_offset, s.channels};
}

}  // namespace

ReferenceOutputs run_reference(const Graph& g, const std::map<std::string, ConvWeights>& weights,
                               const std::vector<uint8_t>& rgb, int valid_w, int valid_h,
                               const std::vector<Intrinsics>& k,
                               std::vector<ref::Tensor>* all_tensors) {
  std::vector<ref::Tensor> t;
  for (const TensorDef& d : g.tensors) t.emplace_back(d.n, d.c, d.h, d.w);
  const Architecture& a = g.arch;
  for (const Node& nd : g.nodes) {
    const ref::Slice out = write_view(t, g, nd.output);
    switch (nd.kind) {
      case OpKind::kInputConvert:
        ref::input_convert(rgb.data(), valid_w, valid_h, a, out);
        break;
      case OpKind::kConv: {
        const ConvWeights& w = weights.at(nd.name);
        ref::ConstSlice res{};
        if (nd.residual.tensor >= 0) res = read_view(t, g, nd.residual);
        ref::conv2d(read_view(t, g, nd.input), w.weight.data(), w.bias.data(), nd.cout, nd.kernel,
                    nd.stride, nd.padding.top, nd.activation, nd.slope,
                    nd.residual.tensor >= 0 ? &res : nullptr, out);
        break;
      }
      case OpKind::kDeconv: {
        const ConvWeights& w = weights.at(nd.name);
        ref::deconv4x4s2(read_view(t, g, nd.input), w.weight.data(), w.bias.data(), nd.cout,
                         nd.activation, nd.slope, out);
        break;
      }
      case OpKind::kMaxPool:
        ref::maxpool3x3s2(read_view(t, g, nd.input), out);
        break;
      case OpKind::kResize:
        ref::resize_bilinear(read_view(t, g, nd.input), nd.align_corners, out);
        break;
      case OpKind::kCamMaps:
        ref::camconv_maps(k, g.w, g.h, out);
        break;
      case OpKind::kHeads:
        ref::heads(read_view(t, g, nd.input), nd.normals, a.focal_normalization,
                   a.inverse_depth_softplus, k, out);
        break;
      case OpKind::kDepthwise: {
        const ConvWeights& w = weights.at(nd.name);
        ref::depthwise_conv2d(read_view(t, g, nd.input), w.weight.data(), w.bias.data(), nd.kernel,
                              nd.stride, nd.padding, nd.activation, nd.slope, out);
        break;
      }
      case OpKind::kUpsample: {
        ref::ConstSlice res{};
        if (nd.residual.tensor >= 0) res = read_view(t, g, nd.residual);
        ref::upsample_nearest(read_view(t, g, nd.input), nd.residual.tensor >= 0 ? &res : nullptr,
                              out);
        break;
      }
      case OpKind::kDepthHeads:
        ref::depth_heads(read_view(t, g, nd.input), a.focal_normalization, k, out);
        break;
    }
  }
  ReferenceOutputs out{t[g.depth_output], t[g.normals_output]};
  if (all_tensors) *all_tensors = std::move(t);
  return out;
}

}  // namespace camdepth
