// 3x3 stride-2 max-pool with padding 1 (the ResNet stem). Padding never wins, as in PyTorch.
__kernel void maxpool3x3s2(__global const float* in, int in_cbt, int in_h, int in_w, int in_halo,
                           int in_cb0, __global float* out, int out_cbt, int out_h, int out_w,
                           int out_halo, int out_cb0, int blocks) {
  const int ox = get_global_id(0), oy = get_global_id(1);
  const int n = get_global_id(2) / blocks, cb = get_global_id(2) % blocks;
  if (ox >= out_w) return;
  float16 m = (float16)(-INFINITY);
  for (int ky = 0; ky < 3; ++ky) {
    const int iy = oy * 2 + ky - 1;
    if (iy < 0 || iy >= in_h) continue;
    for (int kx = 0; kx < 3; ++kx) {
      const int ix = ox * 2 + kx - 1;
      if (ix < 0 || ix >= in_w) continue;
      m = fmax(m,
               vload16(0, in + blocked_index(n, in_cb0 + cb, iy, ix, in_cbt, in_h, in_w, in_halo)));
    }
  }
  vstore16(m, 0, out + blocked_index(n, out_cb0 + cb, oy, ox, out_cbt, out_h, out_w, out_halo));
}
