// Bilinear resize of blocked tensors, PyTorch's interpolate(mode="bilinear") conventions.
inline float source_coordinate(int d, int in_size, int out_size, int align_corners) {
  if (align_corners) return out_size > 1 ? (float)d * (in_size - 1) / (float)(out_size - 1) : 0.0f;
  return fmax(((float)d + 0.5f) * (float)in_size / (float)out_size - 0.5f, 0.0f);
}

__kernel void resize_bilinear(__global const float* in, int in_cbt, int in_h, int in_w, int in_halo,
                              int in_cb0, __global float* out, int out_cbt, int out_h, int out_w,
                              int out_halo, int out_cb0, int blocks, int align_corners) {
  const int ox = get_global_id(0), oy = get_global_id(1);
  const int n = get_global_id(2) / blocks, cb = get_global_id(2) % blocks;
  if (ox >= out_w) return;
  const float sy = source_coordinate(oy, in_h, out_h, align_corners);
  const float sx = source_coordinate(ox, in_w, out_w, align_corners);
  const int y0 = min((int)sy, in_h - 1), x0 = min((int)sx, in_w - 1);
  const int y1 = min(y0 + 1, in_h - 1), x1 = min(x0 + 1, in_w - 1);
  const float ty = sy - y0, tx = sx - x0;
#define AT(y, x) vload16(0, in + blocked_index(n, in_cb0 + cb, y, x, in_cbt, in_h, in_w, in_halo))
  const float16 top = AT(y0, x0) * (1 - tx) + AT(y0, x1) * tx;
  const float16 bot = AT(y1, x0) * (1 - tx) + AT(y1, x1) * tx;
#undef AT
  vstore16(top * (1 - ty) + bot * ty, 0,
           out + blocked_index(n, out_cb0 + cb, oy, ox, out_cbt, out_h, out_w, out_halo));
}

// Nearest-neighbour resize (PyTorch "nearest": source index floor(d * in / out)), plus an
// optional residual of the output's size (FastDepth's additive skips after its x2).
__kernel void upsample_nearest(__global const float* in, int in_cbt, int in_h, int in_w,
                               int in_halo, int in_cb0, __global float* out, int out_cbt, int out_h,
                               int out_w, int out_halo, int out_cb0, __global const float* res,
                               int res_cbt, int res_halo, int res_cb0, int has_res, int blocks) {
  const int ox = get_global_id(0), oy = get_global_id(1);
  const int n = get_global_id(2) / blocks, cb = get_global_id(2) % blocks;
  if (ox >= out_w) return;
  const int sy = oy * in_h / out_h, sx = ox * in_w / out_w;
  float16 v = vload16(0, in + blocked_index(n, in_cb0 + cb, sy, sx, in_cbt, in_h, in_w, in_halo));
  if (has_res)
    v += vload16(0, res + blocked_index(n, res_cb0 + cb, oy, ox, res_cbt, out_h, out_w, res_halo));
  vstore16(v, 0, out + blocked_index(n, out_cb0 + cb, oy, ox, out_cbt, out_h, out_w, out_halo));
}
