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

// The maps are separable: nc_x, fov_x, cc_x depend on the column only, the y maps on the row.
// First one (nc, fov, cc) triple per level column or row and sample, so atan runs w + h
// times instead of 2 w h; then the 2-D kernel only gathers. Both axes in one launch (axis:
// the third index), since a launch costs more than either table.
__kernel void camconv_axis_tables(__global const float4* intrinsics, int full_w, int full_h,
                                  int level_w, int level_h, __global float4* table, int y_offset) {
  const int j = get_global_id(0), n = get_global_id(1), axis = get_global_id(2);
  const int level_size = axis == 0 ? level_w : level_h;
  const int full_size = axis == 0 ? full_w : full_h;
  const int table_offset = axis == 0 ? 0 : y_offset;
  if (j >= level_size) return;
  const float4 k = intrinsics[n];
  const float c = axis == 0 ? k.z : k.w, f = axis == 0 ? k.x : k.y;
  const float xf = full_coordinate(j, level_size, full_size);
  table[table_offset + (size_t)n * level_size + j] =
      (float4)(xf / (full_size - 1) * 2 - 1, interpolated_atan(xf, full_size, c, f),
               (xf - c + 0.5f) / 320.0f, 0.0f);
}

// tables: the x table, then the y table from element y_offset.
__kernel void camconv_maps(__global const float4* tables, int y_offset, __global float* out,
                           int out_cbt, int out_h, int out_w, int out_halo, int out_cb0) {
  const int x = get_global_id(0), y = get_global_id(1), n = get_global_id(2);
  if (x >= out_w) return;
  const float4 tx = tables[(size_t)n * out_w + x];
  const float4 ty = tables[y_offset + (size_t)n * out_h + y];
  float16 v = (float16)(0.0f);
  v.s0 = tx.x;
  v.s1 = ty.x;
  v.s2 = tx.y;
  v.s3 = ty.y;
  v.s4 = tx.z;
  v.s5 = ty.z;
  vstore16(v, 0, out + blocked_index(n, out_cb0, y, x, out_cbt, out_h, out_w, out_halo));
}
