#include "engine/ops/ops.h"

namespace camdepth {

void enqueue_camconv_maps(Device& d, const cl::Buffer& intrinsics, int full_w, int full_h,
                          const DeviceTensor& out) {
  cl::Kernel& k = d.kernel("camconv_maps");
  int a = 0;
  k.setArg(a++, intrinsics);
  k.setArg(a++, full_w);
  k.setArg(a++, full_h);
  k.setArg(a++, out.buffer);
  k.setArg(a++, out.total);
  k.setArg(a++, out.h);
  k.setArg(a++, out.w);
  k.setArg(a++, out.halo);
  k.setArg(a++, out.offset);
  d.launch(k, cl::NDRange(out.w, out.h, out.n));
}

}  // namespace camdepth
