// Layout conversions at the edges of the network, and halo clearing.

// The value the network reads of interleaved 8-bit RGB at p, 0-1: luma.w != 0 for the weighted
// sum luma.xyz in every channel.
inline float3 pixel_value(__global const uchar* p, float4 luma) {
  const float3 c = (float3)(p[0], p[1], p[2]) / 255.0f;
  return luma.w != 0.0f ? (float3)(dot(c, luma.xyz)) : c;
}

// Per image (one work-group of STATISTICS_GROUP each): the gain and offset (float2) that move its
// values to target.x mean and target.y standard deviation, their spread at least min_spread.
// Sums are of value - 0.5, so that E[v^2] - E[v]^2 loses little to cancellation.
#define STATISTICS_GROUP 64
__kernel __attribute__((reqd_work_group_size(STATISTICS_GROUP, 1, 1))) void input_statistics(
    __global const uchar* rgb, int valid_w, int valid_h, float4 luma, float2 target,
    float min_spread, __global float2* affine) {
  const int l = get_local_id(0), n = get_group_id(1);
  const size_t pixels = (size_t)valid_w * valid_h;
  __global const uchar* image = rgb + (size_t)n * pixels * 3;
  const bool grey = luma.w != 0.0f;  // one value per pixel, not three
  float sum = 0.0f, squares = 0.0f;
  for (size_t i = l; i < pixels; i += STATISTICS_GROUP) {
    const float3 v = pixel_value(image + i * 3, luma) - 0.5f;
    sum += grey ? v.x : v.x + v.y + v.z;
    squares += grey ? v.x * v.x : dot(v, v);
  }
  __local float sums[STATISTICS_GROUP], square_sums[STATISTICS_GROUP];
  sums[l] = sum;
  square_sums[l] = squares;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int span = STATISTICS_GROUP / 2; span > 0; span >>= 1) {
    if (l < span) {
      sums[l] += sums[l + span];
      square_sums[l] += square_sums[l + span];
    }
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (l != 0) return;
  const float count = (float)pixels * (grey ? 1.0f : 3.0f);
  const float centred_mean = sums[0] / count;
  const float variance = fmax(square_sums[0] / count - centred_mean * centred_mean, 0.0f);
  const float gain = target.y / fmax(sqrt(variance), min_spread);
  affine[n] = (float2)(gain, target.x - gain * (centred_mean + 0.5f));
}

// 8-bit RGB (n images of valid_w x valid_h, interleaved) to the normalized plain input of
// h x w; pixels beyond the valid region (the padding) are zero. norm: mean.xyz, then 1/std.xyz.
// affine: per image gain and offset from input_statistics, or null (values as they come).
__kernel void input_convert(__global const uchar* rgb, int valid_w, int valid_h, float4 luma,
                            __global const float2* affine, float4 mean, float4 inv_std,
                            __global float* out, int out_ct, int h, int w, int out_halo,
                            int out_c0) {
  const int x = get_global_id(0), y = get_global_id(1), n = get_global_id(2);
  if (x >= w) return;
  float3 v = (float3)(0.0f);
  if (x < valid_w && y < valid_h) {
    v = pixel_value(rgb + (((size_t)n * valid_h + y) * valid_w + x) * 3, luma);
    if (affine) v = v * affine[n].x + affine[n].y;
    v = (v - mean.xyz) * inv_std.xyz;
  }
  const size_t plane = (size_t)(h + 2 * out_halo) * (w + 2 * out_halo);
  const size_t o = plain_index(n, out_c0, y, x, out_ct, h, w, out_halo);
  out[o] = v.x;
  out[o + plane] = v.y;
  out[o + 2 * plane] = v.z;
}

// Bilinear sampling of `channels` planes of one sample of a plain prediction onto the output
// grid: output pixel u maps to (u + 0.5) * scale - 0.5 (clamped), which crops the padding and
// undoes the working-resolution resize in one step. normalize: rescale 3-vectors to unit length.
// interleaved: dst is [out_h][out_w][channels] (an OpenCV multi-channel map), else planar.
__kernel void sample_output(__global const float* src, int src_ct, int h, int w, int src_halo,
                            int c0, int n, int channels, float scale_x, float scale_y,
                            int normalize, int interleaved, __global float* dst, int out_w,
                            int out_h) {
  const int u = get_global_id(0), v = get_global_id(1);
  if (u >= out_w) return;
  const float sx = fmax((u + 0.5f) * scale_x - 0.5f, 0.0f);
  const float sy = fmax((v + 0.5f) * scale_y - 0.5f, 0.0f);
  const int x0 = min((int)sx, w - 1), y0 = min((int)sy, h - 1);
  const int x1 = min(x0 + 1, w - 1), y1 = min(y0 + 1, h - 1);
  const float tx = sx - x0, ty = sy - y0;
  float s[3] = {0.0f, 0.0f, 0.0f};
  for (int c = 0; c < channels; ++c) {
#define AT(y, x) src[plain_index(n, c0 + c, y, x, src_ct, h, w, src_halo)]
    const float top = AT(y0, x0) * (1 - tx) + AT(y0, x1) * tx;
    const float bot = AT(y1, x0) * (1 - tx) + AT(y1, x1) * tx;
#undef AT
    s[c] = top * (1 - ty) + bot * ty;
  }
  if (normalize) {
    const float len = fmax(sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]), 1e-12f);
    s[0] /= len;
    s[1] /= len;
    s[2] /= len;
  }
  const size_t pixel = (size_t)v * out_w + u, plane = (size_t)out_h * out_w;
  for (int c = 0; c < channels; ++c)
    dst[interleaved ? pixel * channels + c : c * plane + pixel] = s[c];
}

// Zeroes the halo ring of `planes` planes (n * blocks for blocked tensors, n * c for plain)
// of lane width 16 or 1. Buffers are shared between tensors, so the ring is cleared per run.
__kernel void clear_halo(__global float* t, int h, int w, int halo, int lanes) {
  const int i = get_global_id(0);
  const int plane = get_global_id(1);
  const int pw = w + 2 * halo;
  const int ring = 2 * halo * pw + 2 * halo * h;
  if (i >= ring) return;
  int y, x;
  if (i < halo * pw) {
    y = i / pw;
    x = i % pw;
  } else if (i < 2 * halo * pw) {
    y = h + halo + (i - halo * pw) / pw;
    x = (i - halo * pw) % pw;
  } else {
    const int j = i - 2 * halo * pw;
    y = halo + j / (2 * halo);
    const int side = j % (2 * halo);
    x = side < halo ? side : w + side;
  }
  __global float* p = t + (((size_t)plane * (h + 2 * halo) + y) * pw + x) * lanes;
  for (int l = 0; l < lanes; ++l) p[l] = 0.0f;
}
