#include "engine/ops/op.h"
#include "engine/ops/ops.h"

namespace camdepth {

size_t camconv_scratch_bytes(const DeviceTensor& out) {
  return size_t(out.n) * (out.w + out.h) * sizeof(cl_float4);
}

void enqueue_camconv_maps(Device& d, const cl::Buffer& intrinsics, int full_w, int full_h,
                          const cl::Buffer& scratch, const DeviceTensor& out) {
  const int y_offset = out.n * out.w;  // in float4 elements: the y table follows the x table
  cl::Kernel& axis = d.kernel("camconv_axis_table");
  for (int a = 0; a < 2; ++a) {
    axis.setArg(0, intrinsics);
    axis.setArg(1, a == 0 ? full_w : full_h);
    axis.setArg(2, a == 0 ? out.w : out.h);
    axis.setArg(3, a);
    axis.setArg(4, scratch);
    axis.setArg(5, a == 0 ? 0 : y_offset);
    d.launch(axis, cl::NDRange(a == 0 ? out.w : out.h, out.n));
  }
  cl::Kernel& k = d.kernel("camconv_maps");
  int i = 0;
  k.setArg(i++, scratch);
  k.setArg(i++, y_offset);
  k.setArg(i++, out.buffer);
  k.setArg(i++, out.total);
  k.setArg(i++, out.h);
  k.setArg(i++, out.w);
  k.setArg(i++, out.halo);
  k.setArg(i++, out.offset);
  d.launch(k, cl::NDRange(out.w, out.h, out.n));
}

const OpDef kCamMapsOp = [] {
  OpDef op{OpKind::kCamMaps, "camconv maps"};
  op.scratch = [](const Device&, const PackedConv*, const DeviceTensor& out) {
    return ConvScratchSize{camconv_scratch_bytes(out) / sizeof(float), 0};
  };
  op.enqueue = [](const DeviceOpArgs& a) {
    enqueue_camconv_maps(a.device, a.intrinsics, a.graph.w, a.graph.h, a.scratch.input, a.output);
  };
  op.reference = [](const ReferenceOpArgs& a) {
    ref::camconv_maps(a.k, a.graph.w, a.graph.h, a.output);
  };
  return op;
}();

}  // namespace camdepth
