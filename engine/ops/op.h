#pragma once
// The op registry: what the graph, the model file, both executors and the profiles need to know
// about one kind of node, in one record per op. An op family's file (engine/ops/<family>.cpp,
// beside its kernels/<family>.cl) defines its records next to its host code, calling its plain
// C++ reference (engine/reference_ops.h); engine/ops/registry.cpp lists the records. The libtorch
// form of each op is train/torch_ops.cpp's, since the engine never links libtorch.
//
// Adding an op: an OpKind, its kernel, its host code and OpDef, its reference, its torch form, and
// a line in each of the two registries.
#include <cstdint>
#include <vector>

#include "engine/camera.h"
#include "engine/graph.h"
#include "engine/model.h"
#include "engine/ops/ops.h"
#include "engine/reference_ops.h"

namespace camdepth {

// One node of one run on an OpenCL device.
struct DeviceOpArgs {
  Device& device;
  const Graph& graph;
  const Node& node;
  DeviceTensor input, output;    // input: empty for ops that read the request only
  const DeviceTensor* residual;  // null: none
  const PackedConv* weights;     // ops with parameters
  // The request: n images of valid_w x valid_h (interleaved 8-bit RGB), float4 (fx, fy, cx, cy)
  // and the depth scale (f_n / f, or 1) per sample.
  const cl::Buffer& rgb;
  int valid_w, valid_h;
  const cl::Buffer& intrinsics;
  const cl::Buffer& depth_scale;
  const ConvScratch& scratch;  // one for all nodes, at least as big as each node asked for
};

// One node of one run of the C++ reference.
struct ReferenceOpArgs {
  const Graph& graph;
  const Node& node;
  ref::ConstSlice input;
  const ref::ConstSlice* residual;  // null: none
  ref::Slice output;
  const ConvWeights* weights;  // ops with parameters
  const uint8_t* rgb;
  int valid_w, valid_h;
  const std::vector<Intrinsics>& k;
};

struct OpDef {
  OpKind kind;
  const char* name;  // in profiles
  // The shape of `<node name>.weight` in the model file. Ops with it also have `<name>.bias`, or
  // the batch norm the graph folds into them (Node::bn_name). Null: an op without parameters.
  std::vector<int> (*weight_shape)(const Node&) = nullptr;
  double (*flops)(const Graph&, const Node&) = nullptr;  // multiply-adds x 2; null: none counted
  // Ops with parameters: the device form of the folded weights, for an input whose physical
  // channel i holds logical channel input_channels[i] (or a zero lane: -1).
  PackedConv (*pack)(Device&, const Graph&, const Node&, const ConvWeights&,
                     const std::vector<int>& input_channels) = nullptr;
  // Device scratch the node needs while it runs; null: none.
  ConvScratchSize (*scratch)(const Device&, const PackedConv*,
                             const DeviceTensor& output) = nullptr;
  void (*enqueue)(const DeviceOpArgs&) = nullptr;
  void (*reference)(const ReferenceOpArgs&) = nullptr;

  bool has_weights() const { return weight_shape != nullptr; }
};

// The record of every OpKind; throws kInvalidModel for a kind without one.
const OpDef& op_def(OpKind kind);

// The records, one per op, for registry.cpp (each defined in its family's file).
extern const OpDef kInputConvertOp, kConvOp, kDeconvOp, kMaxPoolOp, kResizeOp, kUpsampleOp,
    kCamMapsOp, kHeadsOp, kDepthHeadsOp, kDepthwiseOp;

}  // namespace camdepth
