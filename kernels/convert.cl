// Layout conversions at the edges of the network, and halo clearing.

// 8-bit RGB (n images of valid_w x valid_h, interleaved) to the normalized plain input of
// h x w; pixels beyond the valid region (the padding) are zero. norm: mean.xyz, then 1/std.xyz.
__kernel void input_convert(__global const uchar* rgb, int valid_w, int valid_h, float4 mean,
                            float4 inv_std, __global float* out, int out_ct, int h, int w,
                            int out_halo, int out_c0) {
  const int x = get_global_id(0), y = get_global_id(1), n = get_global_id(2);
  if (x >= w) return;
  float3 v = (float3)(0.0f);
  if (x < valid_w && y < valid_h) {
    const size_t i = (((size_t)n * valid_h + y) * valid_w + x) * 3;
    v = ((float3)(rgb[i], rgb[i + 1], rgb[i + 2]) / 255.0f - mean.xyz) * inv_std.xyz;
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
