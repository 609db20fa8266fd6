// Depthwise convolution on blocked activations: one k x k filter per channel, 16 channels of
// a block as one float16, DW_PIX consecutive output pixels of a row per work-item. The input's
// zero halo covers the padding (halo >= max padding), so taps are never bounds-checked.
// Weights are packed [block][tap][16], bias [block][16].
//
// The usual shapes (3x3 and 5x5, stride 1 and 2) are compiled with their kernel size and
// stride, so that the taps unroll and each input vector of a row is loaded once for all the
// pixels that use it; depthwise_conv takes any other shape at run time.
#ifndef DW_PIX
#define DW_PIX 8
#endif

#define DEPTHWISE_BODY(K, S)                                                                   \
  const int x0 = get_global_id(0) * DW_PIX, oy = get_global_id(1);                             \
  const int n = get_global_id(2) / blocks, cb = get_global_id(2) % blocks;                     \
  if (x0 >= out_w) return;                                                                     \
  const float16 b = vload16(cb, bias);                                                         \
  float16 acc[DW_PIX];                                                                         \
  _Pragma("unroll") for (int p = 0; p < DW_PIX; ++p) acc[p] = b;                               \
  __global const float* wb = weights + (size_t)cb * (K) * (K)*16;                              \
  for (int ky = 0; ky < (K); ++ky) {                                                           \
    __global const float* row =                                                                \
        in + blocked_index(n, in_cb0 + cb, oy * (S) + ky - pad_top, x0 * (S)-pad_left, in_cbt, \
                           in_h, in_w, in_halo);                                               \
    _Pragma("unroll") for (int kx = 0; kx < (K); ++kx) {                                       \
      const float16 w = vload16(ky * (K) + kx, wb);                                            \
      _Pragma("unroll") for (int p = 0; p < DW_PIX; ++p) acc[p] =                              \
          fma(vload16(p * (S) + kx, row), w, acc[p]);                                          \
    }                                                                                          \
  }                                                                                            \
  const int count = min(DW_PIX, out_w - x0);                                                   \
  for (int p = 0; p < count; ++p)                                                              \
    vstore16(activate16(acc[p], act, slope), 0,                                                \
             out + blocked_index(n, out_cb0 + cb, oy, x0 + p, out_cbt, out_h, out_w, out_halo));

#define DEPTHWISE_ARGS                                                                             \
  __global const float *in, int in_cbt, int in_h, int in_w, int in_halo, int in_cb0,               \
      __global const float *weights, __global const float *bias, __global float *out, int out_cbt, \
      int out_h, int out_w, int out_halo, int out_cb0, int blocks, int k, int stride, int pad_top, \
      int pad_left, int act, float slope

__kernel void depthwise_conv(DEPTHWISE_ARGS){DEPTHWISE_BODY(k, stride)} __kernel
    void depthwise_conv_k3s1(DEPTHWISE_ARGS){DEPTHWISE_BODY(3, 1)} __kernel
    void depthwise_conv_k3s2(DEPTHWISE_ARGS){DEPTHWISE_BODY(3, 2)} __kernel
    void depthwise_conv_k5s1(DEPTHWISE_ARGS){DEPTHWISE_BODY(5, 1)} __kernel
    void depthwise_conv_k5s2(DEPTHWISE_ARGS) {
  DEPTHWISE_BODY(5, 2)
}
