#include "engine/ops/op.h"
#include "engine/ops/ops.h"

namespace camdepth {

void enqueue_resize(Device& d, const DeviceTensor& in, const DeviceTensor& out,
                    bool align_corners) {
  cl::Kernel& k = d.kernel("resize_bilinear");
  int a = set_tensor_args(k, 0, in);
  a = set_tensor_args(k, a, out);
  k.setArg(a++, out.span);
  k.setArg(a++, align_corners ? 1 : 0);
  d.launch(k, cl::NDRange(out.w, out.h, size_t(out.n) * out.span));
}

void enqueue_upsample_nearest(Device& d, const DeviceTensor& in, const DeviceTensor& out,
                              const DeviceTensor* residual) {
  cl::Kernel& k = d.kernel("upsample_nearest");
  int a = set_tensor_args(k, 0, in);
  a = set_tensor_args(k, a, out);
  const DeviceTensor& res = residual ? *residual : out;  // any buffer when there is none
  k.setArg(a++, res.buffer);
  k.setArg(a++, res.total);
  k.setArg(a++, res.halo);
  k.setArg(a++, res.offset);
  k.setArg(a++, residual ? 1 : 0);
  k.setArg(a++, out.span);
  d.launch(k, cl::NDRange(out.w, out.h, size_t(out.n) * out.span));
}

const OpDef kResizeOp = [] {
  OpDef op{OpKind::kResize, "resize"};
  op.enqueue = [](const DeviceOpArgs& a) {
    enqueue_resize(a.device, a.input, a.output, a.node.align_corners);
  };
  op.reference = [](const ReferenceOpArgs& a) {
    ref::resize_bilinear(a.input, a.node.align_corners, a.output);
  };
  return op;
}();

const OpDef kUpsampleOp = [] {
  OpDef op{OpKind::kUpsample, "upsample"};
  op.enqueue = [](const DeviceOpArgs& a) {
    enqueue_upsample_nearest(a.device, a.input, a.output, a.residual);
  };
  op.reference = [](const ReferenceOpArgs& a) {
    ref::upsample_nearest(a.input, a.residual, a.output);
  };
  return op;
}();

}  // namespace camdepth
