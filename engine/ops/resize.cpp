#include "engine/ops/ops.h"

namespace camdepth {

void enqueue_resize(Device& d, const DeviceTensor& in, const DeviceTensor& out,
                    bool align_corners) {
  cl::Kernel& k = d.kernel("resize_bilinear");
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
  k.setArg(a++, align_corners ? 1 : 0);
  d.launch(k, cl::NDRange(out.w, out.h, size_t(out.n) * out.span));
}

}  // namespace camdepth
