// Winograd F(2x2, 3x3) convolution (stride 1, padding 1) on blocked activations, in three
// kernels: the input transform, 16 independent channel products (one per position of the
// 4x4 transformed tile), and the output transform with bias, residual and activation fused.
// A 3x3 output pair of rows costs 16 instead of 36 multiplies per channel pair; the price is
// the transformed tensors' memory traffic, which is why the host uses this only for wide
// layers.
//
// The host runs the three in bands of tile rows, so that the scratch of a band stays in the
// cache; ty0 is the band's first tile row.
// Scratch layouts, a band's tiles t = (ty - ty0) * tiles_w + tx flattened, padded to tiles_pad:
//   V (transformed input): [n][16 positions][tiles_pad / PIX][cin blocks][PIX][16], so that
//                          a work-item of the products reads one contiguous run
//   M (products):          [n][16 positions][cout blocks][tiles_pad][16]
// Weights U = G g G^T, packed as [16 positions][group][cin/16][16 ci][COB*16 co].
//
// Garbage-safety: the last tile row or column may read one row or column past the input's
// halo (odd sizes). Those values reach only transformed row or column 3, which feeds only
// output row or column 1 of that tile, which lies outside the image and is never stored; no
// value is ever multiplied by zero, so not even a NaN there can leak.

inline size_t winograd_index(int n, int pos, int cb, int t, int blocks, int tiles_pad) {
  return ((((size_t)n * 16 + pos) * blocks + cb) * tiles_pad + t) * 16;
}

inline size_t winograd_input_index(int n, int pos, int cb, int t, int blocks, int tiles_pad) {
  const size_t chunk = ((size_t)n * 16 + pos) * (tiles_pad / PIX) + t / PIX;
  return ((chunk * blocks + cb) * PIX + t % PIX) * 16;
}

// PIX consecutive tiles (one run of V) of one channel block per work-item, each
// V = B^T d B with B^T = [1 0 -1 0; 0 1 1 0; 0 -1 1 0; 0 1 0 -1]. Tiles past the band's
// last are not written.
__kernel void winograd_input_transform(__global const float* in, int in_cbt, int in_h, int in_w,
                                       int in_halo, int in_cb0, int cin_blocks, int ty0,
                                       int tiles_w, int tiles, int tiles_pad, __global float* v) {
  const int chunk = get_global_id(1) * get_global_size(0) + get_global_id(0);
  const int n = get_global_id(2) / cin_blocks, cb = get_global_id(2) % cin_blocks;
  const int pitch = (in_w + 2 * in_halo) * 16;
  for (int p = 0; p < PIX; ++p) {
    const int t = chunk * PIX + p;
    if (t >= tiles) break;
    const int ty = ty0 + t / tiles_w, tx = t % tiles_w;
    __global const float* src =
        in + blocked_index(n, in_cb0 + cb, 2 * ty - 1, 2 * tx - 1, in_cbt, in_h, in_w, in_halo);
    float16 r[4][4];  // B^T d, row by row
#pragma unroll
    for (int x = 0; x < 4; ++x) {
      const float16 d0 = vload16(0, src + x * 16), d1 = vload16(0, src + pitch + x * 16);
      const float16 d2 = vload16(0, src + 2 * pitch + x * 16);
      const float16 d3 = vload16(0, src + 3 * pitch + x * 16);
      r[0][x] = d0 - d2;
      r[1][x] = d1 + d2;
      r[2][x] = d2 - d1;
      r[3][x] = d1 - d3;
    }
#pragma unroll
    for (int y = 0; y < 4; ++y) {
      const float16 o[4] = {r[y][0] - r[y][2], r[y][1] + r[y][2], r[y][2] - r[y][1],
                            r[y][1] - r[y][3]};
#pragma unroll
      for (int x = 0; x < 4; ++x)
        vstore16(o[x], 0, v + winograd_input_index(n, y * 4 + x, cb, t, cin_blocks, tiles_pad));
    }
  }
}

// The products: for each position, M[tile][co] = sum over ci of V[tile][ci] U[ci][co]. Each
// work-item holds COB*16 output channels for PIX consecutive tiles, exactly like the direct
// convolution's register tile with a single tap. Items past the last tile return; the tiles
// between the last one and tiles_pad are computed from unwritten scratch and never read.
inline void winograd_products(__global const float* v, int cin_blocks, int tiles, int tiles_pad,
                              __global const float* u, int groups, __global float* m,
                              int first_lanes, int last_lanes, const int COB, const int EDGES) {
  const int chunk = get_global_id(1) * get_global_size(0) + get_global_id(0);
  const int t0 = chunk * PIX;
  if (t0 >= tiles) return;
  const int g = get_global_id(2) % groups;
  const int pos = (get_global_id(2) / groups) % 16;
  const int n = get_global_id(2) / groups / 16;

  float16 acc[3][PIX];
#pragma unroll
  for (int c = 0; c < 3; ++c)
#pragma unroll
    for (int p = 0; p < PIX; ++p) acc[c][p] = (float16)(0.0f);

  __global const float* vp = v + winograd_input_index(n, pos, 0, t0, cin_blocks, tiles_pad);
  __global const float16* wp =
      (__global const float16*)u + ((size_t)pos * groups + g) * cin_blocks * 16 * COB;
  for (int cb = 0; cb < cin_blocks; ++cb) {
    // Without EDGES the check folds away: the other kernels keep the plain loop.
    const int lanes = EDGES ? block_lanes(cb, cin_blocks, first_lanes, last_lanes) : 16;
    if (lanes == 16) {
#pragma unroll
      for (int ci = 0; ci < 16; ++ci) TILE_FMA(ci, vp[p * 16 + ci]);
    } else {
      for (int ci = 0; ci < lanes; ci += 2) {  // in pairs: a lane past the last is zero
        TILE_FMA(ci, vp[p * 16 + ci]);
        TILE_FMA(ci + 1, vp[p * 16 + ci + 1]);
      }
    }
    vp += PIX * 16;
    wp += 16 * COB;
  }

  const int cout_blocks = groups * COB;
#pragma unroll
  for (int c = 0; c < COB; ++c) {
    __global float* mp = m + winograd_index(n, pos, g * COB + c, t0, cout_blocks, tiles_pad);
#pragma unroll
    for (int p = 0; p < PIX; ++p) vstore16(acc[c][p], 0, mp + p * 16);
  }
}

#define WINOGRAD_PRODUCTS_ARGS                                                                \
  __global const float *v, int cin_blocks, int tiles, int tiles_pad, __global const float *u, \
      int groups, __global float *m, int first_lanes, int last_lanes
#define WINOGRAD_PRODUCTS_PASS \
  v, cin_blocks, tiles, tiles_pad, u, groups, m, first_lanes, last_lanes

__kernel void winograd_products_co16(WINOGRAD_PRODUCTS_ARGS) {
  winograd_products(WINOGRAD_PRODUCTS_PASS, 1, 0);
}
__kernel void winograd_products_co32(WINOGRAD_PRODUCTS_ARGS) {
  winograd_products(WINOGRAD_PRODUCTS_PASS, 2, 0);
}
__kernel void winograd_products_co48(WINOGRAD_PRODUCTS_ARGS) {
  winograd_products(WINOGRAD_PRODUCTS_PASS, 3, 0);
}
// With part-used first or last input blocks (see block_lanes, and conv2d_blocked_s1_*_edges).
__kernel void winograd_products_co16_edges(WINOGRAD_PRODUCTS_ARGS) {
  winograd_products(WINOGRAD_PRODUCTS_PASS, 1, 1);
}
__kernel void winograd_products_co32_edges(WINOGRAD_PRODUCTS_ARGS) {
  winograd_products(WINOGRAD_PRODUCTS_PASS, 2, 1);
}
__kernel void winograd_products_co48_edges(WINOGRAD_PRODUCTS_ARGS) {
  winograd_products(WINOGRAD_PRODUCTS_PASS, 3, 1);
}

// One 2x2 output tile of one channel block per work-item: Y = A^T M A with
// A^T = [1 1 1 0; 0 1 -1 -1], then bias, residual and activation as in the direct kernel.
__kernel void winograd_output_transform(__global const float* m, int cout_blocks, int ty0,
                                        int tiles_pad, __global const float* bias,
                                        __global float* out, int out_cbt, int out_h, int out_w,
                                        int out_halo, int out_cb0, __global const float* res,
                                        int res_cbt, int res_halo, int res_cb0, int has_res,
                                        int act, float slope) {
  const int tx = get_global_id(0), ty = ty0 + get_global_id(1);
  const int n = get_global_id(2) / cout_blocks, cb = get_global_id(2) % cout_blocks;
  const int t = get_global_id(1) * get_global_size(0) + tx;
  float16 r[2][4];  // A^T M, column by column
#pragma unroll
  for (int x = 0; x < 4; ++x) {
    const float16 m0 = vload16(0, m + winograd_index(n, x, cb, t, cout_blocks, tiles_pad));
    const float16 m1 = vload16(0, m + winograd_index(n, 4 + x, cb, t, cout_blocks, tiles_pad));
    const float16 m2 = vload16(0, m + winograd_index(n, 8 + x, cb, t, cout_blocks, tiles_pad));
    const float16 m3 = vload16(0, m + winograd_index(n, 12 + x, cb, t, cout_blocks, tiles_pad));
    r[0][x] = m0 + m1 + m2;
    r[1][x] = m1 - m2 - m3;
  }
  const float16 b = vload16(0, bias + cb * 16);
#pragma unroll
  for (int dy = 0; dy < 2; ++dy) {
    const float16 o[2] = {r[dy][0] + r[dy][1] + r[dy][2], r[dy][1] - r[dy][2] - r[dy][3]};
#pragma unroll
    for (int dx = 0; dx < 2; ++dx) {
      const int oy = 2 * ty + dy, ox = 2 * tx + dx;
      if (oy < out_h && ox < out_w) {
        float16 y = o[dx] + b;
        if (has_res)
          y += vload16(
              0, res + blocked_index(n, res_cb0 + cb, oy, ox, res_cbt, out_h, out_w, res_halo));
        vstore16(activate16(y, act, slope), 0,
                 out + blocked_index(n, out_cb0 + cb, oy, ox, out_cbt, out_h, out_w, out_halo));
      }
    }
  }
}
