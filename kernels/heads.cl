// Prediction heads: raw [inverse depth, confidence, normals xyz] (blocked, lanes 0..4) to
// activated plain maps. Inverse depth is linear or softplus, then scaled per sample by
// f_n / f for focal-normalized models (scale = 1 otherwise); confidence is a sigmoid;
// normals are scaled to unit length.
//
// Each work-item does 16 pixels of a row as float16 vectors: per-pixel scalar exp and log1p
// calls cost more than the convolution that made the raw maps.
inline float16 gather_lane(__global const float* row, int lane, int count) {
  float v[16];
#pragma unroll
  for (int p = 0; p < 16; ++p) v[p] = p < count ? row[p * 16 + lane] : 0.0f;
  return vload16(0, v);
}

inline void store_pixels(float16 v, __global float* dst, int count) {
  if (count == 16) {
    vstore16(v, 0, dst);
    return;
  }
  float tmp[16];
  vstore16(v, 0, tmp);
  for (int p = 0; p < count; ++p) dst[p] = tmp[p];
}

__kernel void prediction_heads(__global const float* raw, int raw_cbt, int h, int w, int raw_halo,
                               int raw_cb0, __global const float* depth_scale, int softplus,
                               int normals, __global float* out, int out_ct, int out_halo,
                               int out_c0) {
  const int x0 = get_global_id(0) * 16, y = get_global_id(1), n = get_global_id(2);
  if (x0 >= w) return;
  const int count = min(16, w - x0);
  __global const float* row = raw + blocked_index(n, raw_cb0, y, x0, raw_cbt, h, w, raw_halo);
  float16 xi = gather_lane(row, 0, count);
  if (softplus) xi = select(log1p(exp(xi)), xi, isgreater(xi, (float16)(20.0f)));
  const size_t plane = (size_t)(h + 2 * out_halo) * (w + 2 * out_halo);
  __global float* o = out + plain_index(n, out_c0, y, x0, out_ct, h, w, out_halo);
  store_pixels(xi * depth_scale[n], o, count);
  store_pixels(1.0f / (1.0f + exp(-gather_lane(row, 1, count))), o + plane, count);
  if (normals) {
    const float16 a = gather_lane(row, 2, count), b = gather_lane(row, 3, count),
                  c = gather_lane(row, 4, count);
    const float16 inv = 1.0f / fmax(sqrt(a * a + b * b + c * c), (float16)(1e-12f));
    store_pixels(a * inv, o + 2 * plane, count);
    store_pixels(b * inv, o + 3 * plane, count);
    store_pixels(c * inv, o + 4 * plane, count);
  }
}
