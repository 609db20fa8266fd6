// The six CAM-Conv maps [nc_x, nc_y, fov_x, fov_y, cc_x, cc_y] at one feature level, written
// into lanes 0..5 of a channel block (lanes 6..15 are zero). The full-resolution maps are
// sampled with bilinear align_corners=True: nc and cc are linear, so they are evaluated at the
// sampled position; fov is not, so its atan values at the two neighbours are interpolated.
// intrinsics: float4 (fx, fy, cx, cy) per sample.

inline float full_coordinate(int j, int level_size, int full_size) {
  return level_size > 1 ? (float)j * (full_size - 1) / (float)(level_size - 1) : 0.0f;
}

inline float interpolated_atan(float xf, int full_size, float c, float f) {
  const int x0 = min((int)xf, full_size - 1);
  const int x1 = min(x0 + 1, full_size - 1);
  const float t = xf - x0;
  return (1 - t) * atan((x0 - c + 0.5f) / f) + t * atan((x1 - c + 0.5f) / f);
}

__kernel void camconv_maps(__global const float4* intrinsics, int full_w, int full_h,
                           __global float* out, int out_cbt, int out_h, int out_w, int out_halo,
                           int out_cb0) {
  const int x = get_global_id(0), y = get_global_id(1), n = get_global_id(2);
  if (x >= out_w) return;
  const float4 k = intrinsics[n];
  const float xf = full_coordinate(x, out_w, full_w);
  const float yf = full_coordinate(y, out_h, full_h);
  float16 v = (float16)(0.0f);
  v.s0 = xf / (full_w - 1) * 2 - 1;
  v.s1 = yf / (full_h - 1) * 2 - 1;
  v.s2 = interpolated_atan(xf, full_w, k.z, k.x);
  v.s3 = interpolated_atan(yf, full_h, k.w, k.y);
  v.s4 = (xf - k.z + 0.5f) / 320.0f;
  v.s5 = (yf - k.w + 0.5f) / 320.0f;
  vstore16(v, 0, out + blocked_index(n, out_cb0, y, x, out_cbt, out_h, out_w, out_halo));
}
