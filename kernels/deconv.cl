// 4x4 stride-2 transposed convolution with padding 1 (the decoder's up-convolution), blocked.
//
// Output pixel (2m + p) receives exactly two taps per axis, kernel index (1 - p) + 2t from
// input m + p - t, t = 0, 1; a one-pixel input halo makes every read unconditional. A
// work-item computes DPIX input positions x both output phases of one output row for COB*16
// channels. Weights are packed as [group][cin/16][4 ky][16 ci][4 kx][COB*16 co].

#define DPIX 4

// Input channel ci of the current block into both phases' accumulators.
#define DECONV_CHANNEL(ci)                                                          \
  {                                                                                 \
    float xv[DPIX + 2];                                                             \
    _Pragma("unroll") for (int q = 0; q < DPIX + 2; ++q) xv[q] = ip[q * 16 + (ci)]; \
    _Pragma("unroll") for (int kx = 0; kx < 4; ++kx) {                              \
      const int px = 1 - (kx & 1), tx = kx >> 1;                                    \
      const float16 w0 = wp[((ci)*4 + kx) * COB];                                   \
      const float16 w1 = COB > 1 ? wp[((ci)*4 + kx) * COB + 1] : (float16)(0.0f);   \
      _Pragma("unroll") for (int p = 0; p < DPIX; ++p) {                            \
        const float16 x = (float16)(xv[p + px - tx + 1]);                           \
        acc[px][0][p] = fma(x, w0, acc[px][0][p]);                                  \
        if (COB > 1) acc[px][1][p] = fma(x, w1, acc[px][1][p]);                     \
      }                                                                             \
    }                                                                               \
  }

// EDGES: the input's first and last blocks may be part-used (see block_lanes), and the loops
// over their channels stop at their last used lane.
inline void deconv_tile(__global const float* in, int in_cbt, int in_h, int in_w, int in_halo,
                        int in_cb0, int cin_blocks, __global const float* wt,
                        __global const float* bias, __global float* out, int out_cbt, int out_halo,
                        int out_cb0, int act, float slope, int groups, int first_lanes,
                        int last_lanes, const int COB, const int EDGES) {
  const int mx0 = get_global_id(0) * DPIX;
  const int oy = get_global_id(1);
  const int n = get_global_id(2) / groups;
  const int g = get_global_id(2) % groups;
  const int py = oy & 1, my = oy >> 1;
  const int out_h = 2 * in_h, out_w = 2 * in_w;

  float16 acc[2][2][DPIX];  // [output phase x][channel block][position]
#pragma unroll
  for (int a = 0; a < 2; ++a)
#pragma unroll
    for (int c = 0; c < 2; ++c)
#pragma unroll
      for (int p = 0; p < DPIX; ++p) acc[a][c][p] = (float16)(0.0f);

  __global const float16* wg =
      (__global const float16*)wt + (size_t)g * cin_blocks * 4 * 16 * 4 * COB;
  for (int cb = 0; cb < cin_blocks; ++cb) {
    const int lanes = EDGES ? block_lanes(cb, cin_blocks, first_lanes, last_lanes) : 16;
    for (int ty = 0; ty < 2; ++ty) {
      const int ky = 1 - py + 2 * ty;
      const int iy = my + py - ty;
      __global const float* ip =
          in + blocked_index(n, in_cb0 + cb, iy, mx0 - 1, in_cbt, in_h, in_w, in_halo);
      __global const float16* wp = wg + ((size_t)cb * 4 + ky) * 16 * 4 * COB;
      if (lanes == 16) {
#pragma unroll
        for (int ci = 0; ci < 16; ++ci) DECONV_CHANNEL(ci)
      } else {
        for (int ci = 0; ci < lanes; ++ci) DECONV_CHANNEL(ci)
      }
    }
  }

  // The pragma matters (about 1.7x here) once COB is constant after inlining; the compiler's
  // "loop not unrolled" warning is about the never-called standalone copy.
#pragma unroll
  for (int c = 0; c < COB; ++c) {
    const int cb = g * COB + c;
    const float16 b = vload16(0, bias + cb * 16);
#pragma unroll
    for (int p = 0; p < DPIX; ++p) {
      if (mx0 + p < in_w) {  // a guard, not a break: loops with breaks do not unroll
#pragma unroll
        for (int px = 0; px < 2; ++px) {
          const int ox = 2 * (mx0 + p) + px;
          vstore16(activate16(acc[px][c][p] + b, act, slope), 0,
                   out + blocked_index(n, out_cb0 + cb, oy, ox, out_cbt, out_h, out_w, out_halo));
        }
      }
    }
  }
}

#define DECONV_ARGS                                                                              \
  __global const float *in, int in_cbt, int in_h, int in_w, int in_halo, int in_cb0,             \
      int cin_blocks, __global const float *wt, __global const float *bias, __global float *out, \
      int out_cbt, int out_halo, int out_cb0, int act, float slope, int groups, int first_lanes, \
      int last_lanes
#define DECONV_PASS                                                                               \
  in, in_cbt, in_h, in_w, in_halo, in_cb0, cin_blocks, wt, bias, out, out_cbt, out_halo, out_cb0, \
      act, slope, groups, first_lanes, last_lanes

__kernel void deconv4x4s2_co32(DECONV_ARGS) { deconv_tile(DECONV_PASS, 2, 0); }
__kernel void deconv4x4s2_co16(DECONV_ARGS) { deconv_tile(DECONV_PASS, 1, 0); }
// The prediction up-convolutions: 2 or 5 channels in one block, so most lanes are empty.
__kernel void deconv4x4s2_co16_edges(DECONV_ARGS) { deconv_tile(DECONV_PASS, 1, 1); }
