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

// Depth heads (engine/reference_ops.h, ref::depth_heads): metric depth d (lane 0 of a blocked
// tensor, for focal f_n) to plain [1/d, confidence, normals] for this sample's camera.
// intrinsics: float4 (fx, fy, cx, cy) of the network input, whose size the depth map has.
inline float dh_depth(__global const float* d, int cbt, int h, int w, int halo, int cb0, int n,
                      int y, int x, float scale, float min_depth) {
  y = clamp(y, 0, h - 1);
  x = clamp(x, 0, w - 1);
  return fmax(d[blocked_index(n, cb0, y, x, cbt, h, w, halo)], min_depth) / scale;
}

inline float3 dh_point(__global const float* d, int cbt, int h, int w, int halo, int cb0, int n,
                       int y, int x, float scale, float min_depth, float4 k) {
  y = clamp(y, 0, h - 1);
  x = clamp(x, 0, w - 1);
  const float z = dh_depth(d, cbt, h, w, halo, cb0, n, y, x, scale, min_depth);
  return (float3)((x + 0.5f - k.z) / k.x * z, (y + 0.5f - k.w) / k.y * z, z);
}

__kernel void depth_heads(__global const float* depth, int cbt, int h, int w, int halo, int cb0,
                          __global const float4* intrinsics, __global const float* depth_scale,
                          float min_depth, float sharpness, __global float* out, int out_ct,
                          int out_halo, int out_c0) {
  const int x = get_global_id(0), y = get_global_id(1), n = get_global_id(2);
  if (x >= w) return;
  const float s = depth_scale[n];
  const float4 k = intrinsics[n];
#define Z(yy, xx) dh_depth(depth, cbt, h, w, halo, cb0, n, yy, xx, s, min_depth)
#define P(yy, xx) dh_point(depth, cbt, h, w, halo, cb0, n, yy, xx, s, min_depth, k)
  const bool valid = depth[blocked_index(n, cb0, y, x, cbt, h, w, halo)] > min_depth;
  const float3 normal = cross(P(y + 1, x) - P(y - 1, x), P(y, x + 1) - P(y, x - 1));
  const float gx = log(Z(y, x + 1)) - log(Z(y, x - 1)), gy = log(Z(y + 1, x)) - log(Z(y - 1, x));
  const float g = 0.5f * sqrt(gx * gx + gy * gy);
  const float z = Z(y, x);
#undef Z
#undef P
  const float3 unit = normal / fmax(length(normal), 1e-12f);
  const size_t plane = (size_t)(h + 2 * out_halo) * (w + 2 * out_halo);
  __global float* o = out + plain_index(n, out_c0, y, x, out_ct, h, w, out_halo);
  o[0] = valid ? 1.0f / z : 0.0f;
  o[plane] = valid ? exp(-sharpness * g) : 0.0f;
  o[2 * plane] = unit.x;
  o[3 * plane] = unit.y;
  o[4 * plane] = unit.z;
}
