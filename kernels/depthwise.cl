// Depthwise convolution on blocked activations: one k x k filter per channel, 16 channels of
// a block as one float16, DW_PIX consecutive output pixels of a row per work-item so that a
// stride-1 row of input taps is loaded once for all of them. The input's zero halo covers the
// padding (halo >= max padding), so taps are never bounds-checked. Weights are packed
// [block][tap][16], bias [block][16].
#ifndef DW_PIX
#define DW_PIX 4
#endif

__kernel void depthwise_conv(__global const float* in, int in_cbt, int in_h, int in_w, int in_halo,
                             int in_cb0, __global const float* weights, __global const float* bias,
                             __global float* out, int out_cbt, int out_h, int out_w, int out_halo,
                             int out_cb0, int blocks, int k, int stride, int pad_top, int pad_left,
                             int act, float slope) {
  const int x0 = get_global_id(0) * DW_PIX, oy = get_global_id(1);
  const int n = get_global_id(2) / blocks, cb = get_global_id(2) % blocks;
  if (x0 >= out_w) return;
  const float16 b = vload16(cb, bias);
  float16 acc[DW_PIX];
#pragma unroll
  for (int p = 0; p < DW_PIX; ++p) acc[p] = b;
  __global const float* wb = weights + (size_t)cb * k * k * 16;
  for (int ky = 0; ky < k; ++ky) {
    const int iy = oy * stride + ky - pad_top;
    __global const float* row =
        in + blocked_index(n, in_cb0 + cb, iy, x0 * stride - pad_left, in_cbt, in_h, in_w, in_halo);
    for (int kx = 0; kx < k; ++kx) {
      const float16 w = vload16(ky * k + kx, wb);
#pragma unroll
      for (int p = 0; p < DW_PIX; ++p) acc[p] = fma(vload16(p * stride + kx, row), w, acc[p]);
    }
  }
  for (int p = 0; p < DW_PIX && x0 + p < out_w; ++p)
    vstore16(activate16(acc[p], act, slope), 0,
             out + blocked_index(n, out_cb0 + cb, oy, x0 + p, out_cbt, out_h, out_w, out_halo));
}
