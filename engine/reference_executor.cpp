#include "engine/reference_executor.h"

#include "engine/ops/op.h"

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
  for (const Node& nd : g.nodes) {
    const OpDef& op = op_def(nd.kind);
    ref::ConstSlice residual{};
    if (nd.residual.tensor >= 0) residual = read_view(t, g, nd.residual);
    op.reference({g, nd, nd.input.tensor >= 0 ? read_view(t, g, nd.input) : ref::ConstSlice{},
                  nd.residual.tensor >= 0 ? &residual : nullptr, write_view(t, g, nd.output),
                  op.has_weights() ? &weights.at(nd.name) : nullptr, rgb.data(), valid_w, valid_h,
                  k});
  }
  ReferenceOutputs out{t[g.depth_output], t[g.normals_output]};
  if (all_tensors) *all_tensors = std::move(t);
  return out;
}

}  // namespace camdepth
