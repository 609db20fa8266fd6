// Shared by every kernel family; prepended to each program's source.
//
// Layouts. Plain: NCHW. Blocked: NCHW16c, [n][c/16][h + 2*halo][w + 2*halo][16]. Every
// tensor may carry a zero halo so that convolutions need no bounds checks; `halo` >= the
// padding of every consumer. Coordinates passed to the index helpers may be negative down to
// -halo.

#define ACT_NONE 0
#define ACT_RELU 1
#define ACT_LEAKY_RELU 2
#define ACT_ELU 3
#define ACT_RELU6 4

inline float16 activate16(float16 v, int act, float slope) {
  if (act == ACT_RELU) return fmax(v, (float16)(0.0f));
  if (act == ACT_LEAKY_RELU) return select(v * slope, v, isgreater(v, (float16)(0.0f)));
  if (act == ACT_ELU) return select(expm1(v), v, isgreater(v, (float16)(0.0f)));
  if (act == ACT_RELU6) return clamp(v, (float16)(0.0f), (float16)(6.0f));
  return v;
}

inline size_t blocked_index(int n, int cb, int y, int x, int cbt, int h, int w, int halo) {
  return ((((size_t)n * cbt + cb) * (h + 2 * halo) + (y + halo)) * (w + 2 * halo) + (x + halo)) *
         16;
}

inline size_t plain_index(int n, int c, int y, int x, int ct, int h, int w, int halo) {
  return (((size_t)n * ct + c) * (h + 2 * halo) + (y + halo)) * (w + 2 * halo) + (x + halo);
}

// The register tile of the convolution kernels: COB*16 output channels (acc[c], weights wp)
// for PIX pixels. Adds input channel ci, whose value at pixel p is X (an expression of p).
#define TILE_FMA(ci, X)                                               \
  {                                                                   \
    const float16 w0_ = wp[(ci)*COB];                                 \
    const float16 w1_ = COB > 1 ? wp[(ci)*COB + 1] : (float16)(0.0f); \
    const float16 w2_ = COB > 2 ? wp[(ci)*COB + 2] : (float16)(0.0f); \
    _Pragma("unroll") for (int p = 0; p < PIX; ++p) {                 \
      const float16 x_ = (float16)(X);                                \
      acc[0][p] = fma(x_, w0_, acc[0][p]);                            \
      if (COB > 1) acc[1][p] = fma(x_, w1_, acc[1][p]);               \
      if (COB > 2) acc[2][p] = fma(x_, w2_, acc[2][p]);               \
    }                                                                 \
  }

// Input channel blocks of a concatenation segment that ends early (the 6 CAM-Conv maps, a 2-
// or 5-channel prediction) hold zeros past their last channel, and so do their weights. In
// the decoder such blocks come first or last in a convolution's input: the used lanes of
// those two come as arguments and the kernels skip the rest. A part-used block in between is
// computed whole, which its zeros make correct.
inline int block_lanes(int cb, int cin_blocks, int first_lanes, int last_lanes) {
  return cb == 0 ? first_lanes : cb == cin_blocks - 1 ? last_lanes : 16;
}
