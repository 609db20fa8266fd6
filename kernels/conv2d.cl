// Direct convolution, any square kernel, stride and padding, on blocked activations.
//
// Each work-item computes COB*16 output channels for PIX consecutive output pixels of one row,
// keeping COB*PIX float16 accumulators in registers; every input value is broadcast into
// COB fused multiply-adds. Weights are pre-packed as [group][cin/16][k*k][16 ci][COB*16 co].
// No local memory and no barriers: on CPU OpenCL (PoCL) they make the compiler spill.
// Bias, residual add and activation are fused into the store; stores go to a channel-block
// offset of the output so that concatenations cost nothing.

#ifndef PIX
#define PIX 8
#endif

inline void conv_blocked_tile(__global const float* in, int in_cbt, int in_h, int in_w, int in_halo,
                              int in_cb0, int cin_blocks, __global const float* wt,
                              __global const float* bias, __global float* out, int out_cbt,
                              int out_h, int out_w, int out_halo, int out_cb0,
                              __global const float* res, int res_cbt, int res_halo, int res_cb0,
                              int has_res, int k, int stride, int pad, int act, float slope,
                              int groups, int first_lanes, int last_lanes, const int COB,
                              const int FIXED_STRIDE, const int EDGES) {
  if (FIXED_STRIDE > 0) stride = FIXED_STRIDE;
  const int ox0 = get_global_id(0) * PIX;
  const int oy = get_global_id(1);
  const int n = get_global_id(2) / groups;
  const int g = get_global_id(2) % groups;
  const int kk = k * k;
  const int pitch_w = in_w + 2 * in_halo;
  const size_t plane = (size_t)(in_h + 2 * in_halo) * pitch_w * 16;
  const int step = stride * 16;

  float16 acc[3][PIX];
#pragma unroll
  for (int c = 0; c < 3; ++c)
#pragma unroll
    for (int p = 0; p < PIX; ++p) acc[c][p] = (float16)(0.0f);

  __global const float* ibase = in + blocked_index(n, in_cb0, oy * stride - pad, ox0 * stride - pad,
                                                   in_cbt, in_h, in_w, in_halo);
  __global const float16* wp = (__global const float16*)wt + (size_t)g * cin_blocks * kk * 16 * COB;
  for (int cb = 0; cb < cin_blocks; ++cb) {
    __global const float* icb = ibase + cb * plane;
    // Without EDGES the check folds away: the other kernels keep the plain loop.
    const int lanes = EDGES ? block_lanes(cb, cin_blocks, first_lanes, last_lanes) : 16;
    for (int t = 0; t < kk; ++t) {
      const int ky = t / k;
      const int kx = t - ky * k;
      __global const float* ip = icb + (ky * pitch_w + kx) * 16;
      if (lanes == 16) {
#pragma unroll
        for (int ci = 0; ci < 16; ++ci) TILE_FMA(ci, ip[p * step + ci]);
      } else {
        for (int ci = 0; ci < lanes; ci += 2) {  // in pairs: a lane past the last is zero
          TILE_FMA(ci, ip[p * step + ci]);
          TILE_FMA(ci + 1, ip[p * step + ci + 1]);
        }
      }
      wp += 16 * COB;
    }
  }

  // The pragma matters (about 1.7x here) once COB is constant after inlining; the compiler's
  // "loop not unrolled" warning is about the never-called standalone copy.
#pragma unroll
  for (int c = 0; c < COB; ++c) {
    const int cb = g * COB + c;
    const float16 b = vload16(0, bias + cb * 16);
#pragma unroll
    for (int p = 0; p < PIX; ++p) {
      const int ox = ox0 + p;
      if (ox < out_w) {  // a guard, not a break: loops with breaks do not unroll
        float16 v = acc[c][p] + b;
        if (has_res)
          v += vload16(
              0, res + blocked_index(n, res_cb0 + cb, oy, ox, res_cbt, out_h, out_w, res_halo));
        vstore16(activate16(v, act, slope), 0,
                 out + blocked_index(n, out_cb0 + cb, oy, ox, out_cbt, out_h, out_w, out_halo));
      }
    }
  }
}

#define CONV_BLOCKED_ARGS                                                                        \
  __global const float *in, int in_cbt, int in_h, int in_w, int in_halo, int in_cb0,             \
      int cin_blocks, __global const float *wt, __global const float *bias, __global float *out, \
      int out_cbt, int out_h, int out_w, int out_halo, int out_cb0, __global const float *res,   \
      int res_cbt, int res_halo, int res_cb0, int has_res, int k, int stride, int pad, int act,  \
      float slope, int groups, int first_lanes, int last_lanes
#define CONV_BLOCKED_PASS                                                                      \
  in, in_cbt, in_h, in_w, in_halo, in_cb0, cin_blocks, wt, bias, out, out_cbt, out_h, out_w,   \
      out_halo, out_cb0, res, res_cbt, res_halo, res_cb0, has_res, k, stride, pad, act, slope, \
      groups, first_lanes, last_lanes

// Stride 1 is compiled separately so that input offsets fold into the loads' immediates.
// 48 output channels per item (COB 3) serve widths of 48 and 144: with 16 or 32 per item those
// layers lose a fifth of their speed to reloading the input.
__kernel void conv2d_blocked_co48(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 3, 0, 0);
}
__kernel void conv2d_blocked_s1_co48(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 3, 1, 0);
}
__kernel void conv2d_blocked_co32(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 2, 0, 0);
}
// Stride 2 (the encoder's down-sampling convolutions) likewise: with the stride a run-time
// value they ran at 55-65% of the stride-1 speed.
__kernel void conv2d_blocked_s2_co16(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 1, 2, 0);
}
__kernel void conv2d_blocked_s2_co32(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 2, 2, 0);
}
__kernel void conv2d_blocked_s2_co48(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 3, 2, 0);
}
__kernel void conv2d_blocked_co16(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 1, 0, 0);
}
__kernel void conv2d_blocked_s1_co32(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 2, 1, 0);
}
__kernel void conv2d_blocked_s1_co16(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 1, 1, 0);
}
// Stride 1 with part-used first or last input blocks (see block_lanes). Separate kernels, because
// the lane checks cost the other convolutions up to a third of their speed (1x1 most).
__kernel void conv2d_blocked_s1_co16_edges(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 1, 1, 1);
}
__kernel void conv2d_blocked_s1_co32_edges(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 2, 1, 1);
}
__kernel void conv2d_blocked_s1_co48_edges(CONV_BLOCKED_ARGS) {
  conv_blocked_tile(CONV_BLOCKED_PASS, 3, 1, 1);
}

// The same for a plain NCHW input with few channels (the RGB stem): weights are packed as
// [group][cin][k*k][COB*16 co] and the channel loop is a runtime loop.
inline void conv_plain_tile(__global const float* in, int in_ct, int in_h, int in_w, int in_halo,
                            int in_c0, int cin, __global const float* wt,
                            __global const float* bias, __global float* out, int out_cbt, int out_h,
                            int out_w, int out_halo, int out_cb0, int k, int stride, int pad,
                            int act, float slope, int groups, const int COB) {
  const int ox0 = get_global_id(0) * PIX;
  const int oy = get_global_id(1);
  const int n = get_global_id(2) / groups;
  const int g = get_global_id(2) % groups;
  const int kk = k * k;
  const int pitch_w = in_w + 2 * in_halo;
  const size_t plane = (size_t)(in_h + 2 * in_halo) * pitch_w;

  float16 acc[2][PIX];
#pragma unroll
  for (int c = 0; c < 2; ++c)
#pragma unroll
    for (int p = 0; p < PIX; ++p) acc[c][p] = (float16)(0.0f);

  __global const float* ibase =
      in + plain_index(n, in_c0, oy * stride - pad, ox0 * stride - pad, in_ct, in_h, in_w, in_halo);
  __global const float16* wp = (__global const float16*)wt + (size_t)g * cin * kk * COB;
  for (int ci = 0; ci < cin; ++ci) {
    for (int ky = 0; ky < k; ++ky) {
      __global const float* ip = ibase + ci * plane + ky * pitch_w;
      for (int kx = 0; kx < k; ++kx) {
        const float16 w0 = wp[0];
        const float16 w1 = COB > 1 ? wp[1] : (float16)(0.0f);
#pragma unroll
        for (int p = 0; p < PIX; ++p) {
          const float16 x = (float16)(ip[p * stride + kx]);
          acc[0][p] = fma(x, w0, acc[0][p]);
          if (COB > 1) acc[1][p] = fma(x, w1, acc[1][p]);
        }
        wp += COB;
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
    for (int p = 0; p < PIX; ++p) {
      const int ox = ox0 + p;
      if (ox < out_w)
        vstore16(activate16(acc[c][p] + b, act, slope), 0,
                 out + blocked_index(n, out_cb0 + cb, oy, ox, out_cbt, out_h, out_w, out_halo));
    }
  }
}

#define CONV_PLAIN_ARGS                                                                       \
  __global const float *in, int in_ct, int in_h, int in_w, int in_halo, int in_c0, int cin,   \
      __global const float *wt, __global const float *bias, __global float *out, int out_cbt, \
      int out_h, int out_w, int out_halo, int out_cb0, int k, int stride, int pad, int act,   \
      float slope, int groups
#define CONV_PLAIN_PASS                                                                       \
  in, in_ct, in_h, in_w, in_halo, in_c0, cin, wt, bias, out, out_cbt, out_h, out_w, out_halo, \
      out_cb0, k, stride, pad, act, slope, groups

__kernel void conv2d_plain_co32(CONV_PLAIN_ARGS) { conv_plain_tile(CONV_PLAIN_PASS, 2); }
__kernel void conv2d_plain_co16(CONV_PLAIN_ARGS) { conv_plain_tile(CONV_PLAIN_PASS, 1); }

// Convolutions with few outputs (the prediction heads: 2 or 5 channels) on blocked input.
// A 16-channel tile would spend 16 lanes of FMAs on 2 or 5 useful channels; here each
// work-item keeps one float16 accumulator per output channel and pixel, multiplying 16 input
// channels lane by lane, and sums across the lanes once at the end. Weights are packed as
// [cin/16][k*k][CO][16 ci]. The output is one block with lanes CO..15 zero.
// The arguments are those of conv_blocked_tile (groups is 1).
inline void conv_few_tile(__global const float* in, int in_cbt, int in_h, int in_w, int in_halo,
                          int in_cb0, int cin_blocks, __global const float* wt,
                          __global const float* bias, __global float* out, int out_cbt, int out_h,
                          int out_w, int out_halo, int out_cb0, __global const float* res,
                          int res_cbt, int res_halo, int res_cb0, int has_res, int k, int stride,
                          int pad, int act, float slope, int groups, int first_lanes,
                          int last_lanes, const int CO, const int SP) {
  const int ox0 = get_global_id(0) * SP;
  const int oy = get_global_id(1);
  const int n = get_global_id(2);
  const int kk = k * k;
  const int pitch_w = in_w + 2 * in_halo;
  const size_t plane = (size_t)(in_h + 2 * in_halo) * pitch_w * 16;
  const int step = stride * 16;

  float16 acc[5][8];
#pragma unroll
  for (int c = 0; c < 5; ++c)
#pragma unroll
    for (int p = 0; p < 8; ++p) acc[c][p] = (float16)(0.0f);

  __global const float* ibase = in + blocked_index(n, in_cb0, oy * stride - pad, ox0 * stride - pad,
                                                   in_cbt, in_h, in_w, in_halo);
  __global const float16* wp = (__global const float16*)wt;
  for (int cb = 0; cb < cin_blocks; ++cb) {
    __global const float* icb = ibase + cb * plane;
    for (int t = 0; t < kk; ++t) {
      const int ky = t / k;
      const int kx = t - ky * k;
      __global const float* ip = icb + (ky * pitch_w + kx) * 16;
      float16 x[8];
#pragma unroll
      for (int p = 0; p < SP; ++p) x[p] = vload16(0, ip + p * step);
#pragma unroll
      for (int c = 0; c < CO; ++c) {
        const float16 w = wp[c];
#pragma unroll
        for (int p = 0; p < SP; ++p) acc[c][p] = fma(x[p], w, acc[c][p]);
      }
      wp += CO;
    }
  }

#pragma unroll
  for (int p = 0; p < SP; ++p) {
    const int ox = ox0 + p;
    if (ox < out_w) {
      float v[16];
#pragma unroll
      for (int c = 0; c < 16; ++c) v[c] = 0.0f;
#pragma unroll
      for (int c = 0; c < CO; ++c) {
        const float8 h8 = acc[c][p].lo + acc[c][p].hi;
        const float4 h4 = h8.lo + h8.hi;
        const float2 h2 = h4.lo + h4.hi;
        v[c] = h2.x + h2.y + bias[c];
      }
      float16 o = vload16(0, v);
      if (has_res)
        o += vload16(0, res + blocked_index(n, res_cb0, oy, ox, res_cbt, out_h, out_w, res_halo));
      vstore16(activate16(o, act, slope), 0,
               out + blocked_index(n, out_cb0, oy, ox, out_cbt, out_h, out_w, out_halo));
    }
  }
}

// SP pixels per item: CO * SP accumulators plus SP inputs stay within 32 vector registers.
__kernel void conv2d_few_co2(CONV_BLOCKED_ARGS) { conv_few_tile(CONV_BLOCKED_PASS, 2, 8); }
__kernel void conv2d_few_co5(CONV_BLOCKED_ARGS) { conv_few_tile(CONV_BLOCKED_PASS, 5, 4); }
