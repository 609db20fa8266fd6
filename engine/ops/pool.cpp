#include "engine/ops/op.h"
#include "engine/ops/ops.h"

namespace camdepth {

void enqueue_maxpool(Device& d, const DeviceTensor& in, const DeviceTensor& out) {
  cl::Kernel& k = d.kernel("maxpool3x3s2");
  int a = set_tensor_args(k, 0, in);
  a = set_tensor_args(k, a, out);
  k.setArg(a++, out.span);
  d.launch(k, cl::NDRange(out.w, out.h, size_t(out.n) * out.span));
}

const OpDef kMaxPoolOp = [] {
  OpDef op{OpKind::kMaxPool, "maxpool"};
  op.enqueue = [](const DeviceOpArgs& a) { enqueue_maxpool(a.device, a.input, a.output); };
  op.reference = [](const ReferenceOpArgs& a) { ref::maxpool3x3s2(a.input, a.output); };
  return op;
}();

}  // namespace camdepth
