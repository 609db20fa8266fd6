// Prediction heads: raw [inverse depth, confidence, normals xyz] (blocked, lanes 0..4) to
// activated plain maps. Inverse depth is linear or softplus, then scaled per sample by
// f_n / f for focal-normalized models (scale = 1 otherwise); confidence is a sigmoid;
// normals are scaled to unit length.
__kernel void prediction_heads(__global const float* raw, int raw_cbt, int h, int w, int raw_halo,
                               int raw_cb0, __global const float* depth_scale, int softplus,
                               int normals, __global float* out, int out_ct, int out_halo,
                               int out_c0) {
  const int x = get_global_id(0), y = get_global_id(1), n = get_global_id(2);
  if (x >= w) return;
  const float16 r = vload16(0, raw + blocked_index(n, raw_cb0, y, x, raw_cbt, h, w, raw_halo));
  float xi = r.s0;
  if (softplus) xi = xi > 20.0f ? xi : log1p(exp(xi));
  const size_t plane = (size_t)(h + 2 * out_halo) * (w + 2 * out_halo);
  const size_t o = plain_index(n, out_c0, y, x, out_ct, h, w, out_halo);
  out[o] = xi * depth_scale[n];
  out[o + plane] = 1.0f / (1.0f + exp(-r.s1));
  if (normals) {
    const float3 v = (float3)(r.s2, r.s3, r.s4);
    const float3 u = v / fmax(length(v), 1e-12f);
    out[o + 2 * plane] = u.x;
    out[o + 3 * plane] = u.y;
    out[o + 4 * plane] = u.z;
  }
}
