#pragma once
// Runs a graph on an OpenCL device. Built once per input shape: tensor layouts, halos and
// buffers are planned here (buffers shared between tensors whose lifetimes do not overlap),
// then every run enqueues the whole network on the device's in-order queue.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "engine/graph.h"
#include "engine/ops/ops.h"

namespace camdepth {

// Weights packed for one device, keyed by conv name; independent of the input size.
using PackedWeights = std::map<std::string, PackedConv>;
PackedWeights pack_weights(Device& d, const Graph& g,
                           const std::map<std::string, ConvWeights>& weights);

// For conv inputs: the logical channel behind each physical channel of view v (blocked
// layouts pad every segment to 16 channels), or -1.
std::vector<int> physical_channels(const Graph& g, View v);

class Executor {
 public:
  // share_buffers = false gives every tensor its own buffer, so that tests can inspect each
  // intermediate result after a run. share_with: another executor that never runs at the same
  // time as this one (the same engine); its big enough buffers are taken instead of allocating.
  Executor(Device& d, const Graph& g, const PackedWeights& weights, bool share_buffers = true,
           const Executor* share_with = nullptr);
  // Enqueues the network for rgb (n images of valid_w x valid_h, interleaved, already on the
  // device) and per-sample network intrinsics. Does not wait.
  void enqueue(const cl::Buffer& rgb, int valid_w, int valid_h, const std::vector<Intrinsics>& k);
  // The same in parts, for per-layer profiling: the inputs, then node i (with the halo
  // clearing that precedes it). enqueue() is set_inputs() followed by every node in order.
  void set_inputs(const cl::Buffer& rgb, int valid_w, int valid_h,
                  const std::vector<Intrinsics>& k);
  void enqueue_node(size_t i);
  const Graph& graph() const { return graph_; }
  DeviceTensor tensor(int id) const { return whole(id); }
  size_t device_bytes() const { return device_bytes_; }  // allocated by this executor

 private:
  DeviceTensor whole(int id) const;
  DeviceTensor view(View v) const;
  void plan(bool share_buffers, const std::vector<cl::Buffer>& reuse);

  Device& device_;
  Graph graph_;
  const PackedWeights& weights_;
  std::vector<int> halo_;
  std::vector<std::vector<int>> segment_offset_;  // physical offset of each segment
  std::vector<int> total_;                        // physical blocks (blocked) or channels
  std::vector<cl::Buffer> buffer_of_;             // per tensor (shared cl_mem objects)
  std::vector<cl::Buffer> slots_;                 // the distinct activation buffers
  // Tensors whose halo is cleared just before node i runs: their first producer. Earlier
  // would be wrong, since the buffer may still hold a previous tensor's data.
  std::vector<std::vector<int>> clear_before_;
  // A buffer is shared only by tensors of one plane geometry (layout, size, halo), and kernels
  // store only inside a tensor's interior, so once cleared the halos stay zero from run to run:
  // they are cleared again only when another executor has run in the same buffers since
  // (last_run_, shared with share_with) or this one has not run yet. Each clear is a kernel
  // launch, and a launch costs about as much as a small layer.
  std::shared_ptr<uint64_t> last_run_;
  uint64_t id_ = 0;
  std::vector<char> clear_pending_;  // per node, for this run
  cl::Buffer intrinsics_, depth_scale_;
  ConvScratch scratch_;  // what the ops ask for (OpDef::scratch), shared by all nodes
  cl::Buffer rgb_;
  std::vector<cl_float4> intrinsics_host_;  // kept alive until the non-blocking writes finish
  std::vector<float> depth_scale_host_;
  int valid_w_ = 0, valid_h_ = 0;
  size_t device_bytes_ = 0;
};

}  // namespace camdepth
