#include <algorithm>

#include "engine/ops/op.h"
#include "engine/ops/ops.h"

namespace camdepth {

size_t camconv_scratch_bytes(const DeviceTensor& out) {
  return size_t(out.n) * (out.w + out.h) * sizeof(cl_float4);
}

void enqueue_camconv_maps(Device& d, const cl::Buffer& intrinsics, int full_w, int full_h,
                          const cl::Buffer& scratch, const DeviceTensor& out) {
  const int y_offset = out.n * out.w;  // in float4 elements: the y table follows the x table
  cl::Kernel& axes = d.kernel("camconv_axis_tables");
  int a = 0;
  axes.setArg(a++, intrinsics);
  axes.setArg(a++, full_w);
  axes.setArg(a++, full_h);
  axes.setArg(a++, out.w);
  axes.setArg(a++, out.h);
  axes.setArg(a++, scratch);
  axes.setArg(a++, y_offset);
  d.launch(axes, cl::NDRange(std::max(out.w, out.h), out.n, 2));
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
