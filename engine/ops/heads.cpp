#include "engine/ops/ops.h"

namespace camdepth {

void enqueue_heads(Device& d, const DeviceTensor& raw, const cl::Buffer& depth_scale, bool softplus,
                   bool normals, const DeviceTensor& out) {
  cl::Kernel& k = d.kernel("prediction_heads");
  int a = 0;
  k.setArg(a++, raw.buffer);
  k.setArg(a++, raw.total);
  k.setArg(a++, raw.h);
  k.setArg(a++, raw.w);
  k.setArg(a++, raw.halo);
  k.setArg(a++, raw.offset);
  k.setArg(a++, depth_scale);
  k.setArg(a++, softplus ? 1 : 0);
  k.setArg(a++, normals ? 1 : 0);
  k.setArg(a++, out.buffer);
  k.setArg(a++, out.total);
  k.setArg(a++, out.halo);
  k.setArg(a++, out.offset);
  d.launch(k, cl::NDRange((raw.w + 15) / 16, raw.h, raw.n));
}

}  // namespace camdepth
