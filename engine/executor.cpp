#include "engine/executor.h"

#include <algorithm>
#include <atomic>
#include <tuple>

#include "engine/error.h"
#include "engine/ops/op.h"

namespace camdepth {
namespace {

int padded16(int c) { return (c + 15) / 16 * 16; }

}  // namespace

std::vector<int> physical_channels(const Graph& g, View v) {
  const TensorDef& t = g.tensors[v.tensor];
  const bool blocked = t.layout == Layout::kBlocked16;
  std::vector<int> map;
  int logical = 0;
  for (size_t s = 0; s < t.segments.size(); ++s) {
    if (v.segment >= 0 && static_cast<int>(s) != v.segment) continue;
    const int c = t.segments[s].channels;
    for (int i = 0; i < c; ++i) map.push_back(logical + i);
    if (blocked) map.resize(map.size() + (padded16(c) - c), -1);
    logical += c;
  }
  return map;
}

PackedWeights pack_weights(Device& d, const Graph& g,
                           const std::map<std::string, ConvWeights>& weights) {
  PackedWeights packed;
  for (const Node& nd : g.nodes) {
    const OpDef& op = op_def(nd.kind);
    if (!op.has_weights()) continue;
    const auto it = weights.find(nd.name);
    if (it == weights.end()) fail(ErrorKind::kInvalidModel, "no weights for " + nd.name);
    packed[nd.name] = op.pack(d, g, nd, it->second, physical_channels(g, nd.input));
  }
  return packed;
}

Executor::Executor(Device& d, const Graph& g, const PackedWeights& weights, bool share_buffers,
                   const Executor* share_with)
    : device_(d), graph_(g), weights_(weights) {
  static std::atomic<uint64_t> next_id{1};
  id_ = next_id++;
  last_run_ = share_with ? share_with->last_run_ : std::make_shared<uint64_t>(0);
  plan(share_buffers, share_with ? share_with->slots_ : std::vector<cl::Buffer>{});
}

void Executor::plan(bool share_buffers, const std::vector<cl::Buffer>& reuse) {
  const auto& tensors = graph_.tensors;
  const size_t count = tensors.size();
  halo_.assign(count, 0);
  for (const Node& nd : graph_.nodes)
    if (nd.input.tensor >= 0) halo_[nd.input.tensor] = std::max(halo_[nd.input.tensor], nd.pad);
  segment_offset_.resize(count);
  total_.assign(count, 0);
  for (size_t t = 0; t < count; ++t) {
    const bool blocked = tensors[t].layout == Layout::kBlocked16;
    for (const Segment& s : tensors[t].segments) {
      segment_offset_[t].push_back(total_[t]);
      total_[t] += blocked ? padded16(s.channels) / 16 : s.channels;
    }
  }

  // Lifetimes in node order; the network outputs live to the end.
  std::vector<int> first(count, -1), last(count, -1);
  for (size_t i = 0; i < graph_.nodes.size(); ++i) {
    const Node& nd = graph_.nodes[i];
    const int o = nd.output.tensor;
    if (first[o] < 0) first[o] = static_cast<int>(i);
    last[o] = std::max(last[o], static_cast<int>(i));
    for (const View* v : {&nd.input, &nd.residual})
      if (v->tensor >= 0) last[v->tensor] = std::max(last[v->tensor], static_cast<int>(i));
  }
  const int end = static_cast<int>(graph_.nodes.size());
  last[graph_.depth_output] = end;
  last[graph_.normals_output] = end;
  if (!share_buffers) std::fill(last.begin(), last.end(), end);
  clear_before_.assign(graph_.nodes.size(), {});
  clear_pending_.assign(graph_.nodes.size(), 1);
  for (size_t t = 0; t < count; ++t)
    if (first[t] >= 0 && halo_[t] > 0) clear_before_[first[t]].push_back(static_cast<int>(t));

  // Greedy best-fit reuse of buffers. A buffer holding tensors with a halo holds only tensors
  // of their plane geometry (see last_run_); tensors without one share among themselves.
  using Geometry = std::tuple<Layout, int, int, int>;
  auto geometry = [&](size_t t) {
    if (halo_[t] == 0) return Geometry{Layout::kPlain, 0, 0, 0};
    return Geometry{tensors[t].layout, tensors[t].h, tensors[t].w, halo_[t]};
  };
  struct Slot {
    cl::Buffer buffer;
    size_t bytes;
    bool busy;
    Geometry geometry;
  };
  std::vector<Slot> slots;
  std::vector<int> slot_of(count, -1);
  std::vector<std::pair<cl::Buffer, size_t>> spare;
  for (const cl::Buffer& b : reuse) spare.push_back({b, b.getInfo<CL_MEM_SIZE>()});
  // The smallest spare buffer that fits, else a new one.
  auto new_slot = [&](size_t bytes) -> Slot {
    int fit = -1;
    for (size_t i = 0; i < spare.size(); ++i)
      if (spare[i].second >= bytes && (fit < 0 || spare[i].second < spare[fit].second))
        fit = static_cast<int>(i);
    if (fit >= 0) {
      Slot s{spare[fit].first, spare[fit].second, false, {}};
      spare.erase(spare.begin() + fit);
      return s;
    }
    device_bytes_ += bytes;
    return {cl::Buffer(device_.context(), CL_MEM_READ_WRITE, bytes), bytes, false, {}};
  };
  buffer_of_.resize(count);
  for (int i = 0; i < end; ++i) {
    for (size_t t = 0; t < count; ++t) {
      if (first[t] != i) continue;
      const size_t bytes = whole(static_cast<int>(t)).floats() * sizeof(float);
      int best = -1;
      for (size_t s = 0; s < slots.size(); ++s)
        if (!slots[s].busy && slots[s].geometry == geometry(t) && slots[s].bytes >= bytes &&
            (best < 0 || slots[s].bytes < slots[best].bytes))
          best = static_cast<int>(s);
      if (best < 0) {
        slots.push_back(new_slot(bytes));
        best = static_cast<int>(slots.size()) - 1;
        slots[best].geometry = geometry(t);
      }
      slots[best].busy = true;
      slot_of[t] = best;
      buffer_of_[t] = slots[best].buffer;
    }
    for (size_t t = 0; t < count; ++t)
      if (last[t] == i && slot_of[t] >= 0) slots[slot_of[t]].busy = false;
  }
  // One scratch pair for all nodes (Winograd's transformed tensors, the CAM-Conv axis tables),
  // sized for the largest: the queue is in order, so they never overlap.
  ConvScratchSize need;
  for (const Node& nd : graph_.nodes) {
    const OpDef& op = op_def(nd.kind);
    if (!op.scratch) continue;
    const ConvScratchSize s =
        op.scratch(device_, op.has_weights() ? &weights_.at(nd.name) : nullptr, view(nd.output));
    need.input_floats = std::max(need.input_floats, s.input_floats);
    need.product_floats = std::max(need.product_floats, s.product_floats);
  }
  if (need.input_floats > 0) {
    slots.push_back(new_slot(need.input_floats * sizeof(float)));
    scratch_.input = slots.back().buffer;
  }
  if (need.product_floats > 0) {
    slots.push_back(new_slot(need.product_floats * sizeof(float)));
    scratch_.products = slots.back().buffer;
  }
  scratch_.size = need;
  for (const Slot& s : slots) slots_.push_back(s.buffer);
  intrinsics_ = cl::Buffer(device_.context(), CL_MEM_READ_ONLY, sizeof(cl_float4) * graph_.n);
  depth_scale_ = cl::Buffer(device_.context(), CL_MEM_READ_ONLY, sizeof(float) * graph_.n);
}

DeviceTensor Executor::whole(int id) const {
  const TensorDef& t = graph_.tensors[id];
  DeviceTensor d;
  if (id < static_cast<int>(buffer_of_.size())) d.buffer = buffer_of_[id];
  d.layout = t.layout;
  d.n = t.n;
  d.h = t.h;
  d.w = t.w;
  d.halo = halo_[id];
  d.total = total_[id];
  d.offset = 0;
  d.span = total_[id];
  return d;
}

DeviceTensor Executor::view(View v) const {
  DeviceTensor d = whole(v.tensor);
  if (v.segment < 0) return d;
  const TensorDef& t = graph_.tensors[v.tensor];
  d.offset = segment_offset_[v.tensor][v.segment];
  const int c = t.segments[v.segment].channels;
  d.span = t.layout == Layout::kBlocked16 ? padded16(c) / 16 : c;
  return d;
}

void Executor::enqueue(const cl::Buffer& rgb, int valid_w, int valid_h,
                       const std::vector<Intrinsics>& k) {
  set_inputs(rgb, valid_w, valid_h, k);
  for (size_t i = 0; i < graph_.nodes.size(); ++i) enqueue_node(i);
}

void Executor::set_inputs(const cl::Buffer& rgb, int valid_w, int valid_h,
                          const std::vector<Intrinsics>& k) {
  if (static_cast<int>(k.size()) != graph_.n)
    fail(ErrorKind::kInvalidArgument, "one intrinsics per image is needed");
  if (valid_w > graph_.w || valid_h > graph_.h)
    fail(ErrorKind::kInvalidArgument, "the image is larger than the planned network input");
  // Members, not locals: the writes below do not wait, and a later set_inputs() first waits
  // for the queue so that they are never overwritten while in flight.
  device_.queue().finish();
  std::vector<cl_float4>& ks = intrinsics_host_;
  std::vector<float>& scale = depth_scale_host_;
  ks.resize(k.size());
  scale.assign(k.size(), 1.f);
  const auto& fn = graph_.arch.focal_normalization;
  for (size_t i = 0; i < k.size(); ++i) {
    ks[i] = {{float(k[i].fx), float(k[i].fy), float(k[i].cx), float(k[i].cy)}};
    if (fn) scale[i] = float(*fn / k[i].mean_focal());
  }
  cl::CommandQueue& q = device_.queue();
  q.enqueueWriteBuffer(intrinsics_, CL_FALSE, 0, ks.size() * sizeof(cl_float4), ks.data());
  q.enqueueWriteBuffer(depth_scale_, CL_FALSE, 0, scale.size() * sizeof(float), scale.data());
  rgb_ = rgb;
  valid_w_ = valid_w;
  valid_h_ = valid_h;
  if (*last_run_ != id_) clear_pending_.assign(graph_.nodes.size(), 1);
  *last_run_ = id_;
}

void Executor::enqueue_node(size_t i) {
  const Node& nd = graph_.nodes[i];
  if (clear_pending_[i]) {
    for (int t : clear_before_[i]) enqueue_clear_halo(device_, whole(t));
    clear_pending_[i] = 0;
  }
  const OpDef& op = op_def(nd.kind);
  DeviceTensor residual;
  if (nd.residual.tensor >= 0) residual = view(nd.residual);
  op.enqueue({device_, graph_, nd, nd.input.tensor >= 0 ? view(nd.input) : DeviceTensor{},
              view(nd.output), nd.residual.tensor >= 0 ? &residual : nullptr,
              op.has_weights() ? &weights_.at(nd.name) : nullptr, rgb_, valid_w_, valid_h_,
              intrinsics_, depth_scale_, scratch_});
}

}  // namespace camdepth
