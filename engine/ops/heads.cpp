#include "engine/ops/op.h"
#include "engine/ops/ops.h"
#include "engine/reference_ops.h"

namespace camdepth {

void enqueue_heads(Device& d, const DeviceTensor& raw, const cl::Buffer& depth_scale, bool softplus,
                   bool normals, const DeviceTensor& out) {
  cl::Kernel& k = d.kernel("prediction_heads");
  int a = set_tensor_args(k, 0, raw);
  k.setArg(a++, depth_scale);
  k.setArg(a++, softplus ? 1 : 0);
  k.setArg(a++, normals ? 1 : 0);
  k.setArg(a++, out.buffer);
  k.setArg(a++, out.total);
  k.setArg(a++, out.halo);
  k.setArg(a++, out.offset);
  d.launch(k, cl::NDRange((raw.w + 15) / 16, raw.h, raw.n));
}

void enqueue_depth_heads(Device& d, const DeviceTensor& depth, const cl::Buffer& intrinsics,
                         const cl::Buffer& depth_scale, const DeviceTensor& out) {
  cl::Kernel& k = d.kernel("depth_heads");
  int a = set_tensor_args(k, 0, depth);
  k.setArg(a++, intrinsics);
  k.setArg(a++, depth_scale);
  k.setArg(a++, ref::kMinDepthHeadsInput);
  k.setArg(a++, ref::kDepthHeadsEdgeSharpness);
  k.setArg(a++, out.buffer);
  k.setArg(a++, out.total);
  k.setArg(a++, out.halo);
  k.setArg(a++, out.offset);
  d.launch(k, cl::NDRange(depth.w, depth.h, depth.n));
}

const OpDef kHeadsOp = [] {
  OpDef op{OpKind::kHeads, "heads"};
  op.enqueue = [](const DeviceOpArgs& a) {
    enqueue_heads(a.device, a.input, a.depth_scale, a.graph.arch.inverse_depth_softplus,
                  a.node.normals, a.output);
  };
  op.reference = [](const ReferenceOpArgs& a) {
    const Architecture& arch = a.graph.arch;
    ref::heads(a.input, a.node.normals, arch.focal_normalization, arch.inverse_depth_softplus, a.k,
               a.output);
  };
  return op;
}();

const OpDef kDepthHeadsOp = [] {
  OpDef op{OpKind::kDepthHeads, "depth heads"};
  op.enqueue = [](const DeviceOpArgs& a) {
    enqueue_depth_heads(a.device, a.input, a.intrinsics, a.depth_scale, a.output);
  };
  op.reference = [](const ReferenceOpArgs& a) {
    ref::depth_heads(a.input, a.graph.arch.focal_normalization, a.k, a.output);
  };
  return op;
}();

}  // namespace camdepth
