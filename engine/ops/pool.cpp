#include "engine/ops/ops.h"

namespace camdepth {

void enqueue_maxpool(Device& d, const DeviceTensor& in, const DeviceTensor& out) {
  cl::Kernel& k = d.kernel("maxpool3x3s2");
  int a = 0;
  for (const DeviceTensor* t : {&in, &out}) {
    k.setArg(a++, t->buffer);
    k.setArg(a++, t->total);
    k.setArg(a++, t->h);
    k.setArg(a++, t->w);
    k.setArg(a++, t->halo);
    k.setArg(a++, t->offset);
  }
  k.setArg(a++, out.span);
  d.launch(k, cl::NDRange(out.w, out.h, size_t(out.n) * out.span));
}

}  // namespace camdepth
