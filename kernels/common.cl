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

inline float16 activate16(float16 v, int act, float slope) {
  if (act == ACT_RELU) return fmax(v, (float16)(0.0f));
  if (act == ACT_LEAKY_RELU) return select(v * slope, v, isgreater(v, (float16)(0.0f)));
  if (act == ACT_ELU) return select(expm1(v), v, isgreater(v, (float16)(0.0f)));
  return v;
}

inline size_t blocked_index(int n, int cb, int y, int x, int cbt, int h, int w, int halo) {
  return ((((size_t)n * cbt + cb) * (h + 2 * halo) + (y + halo)) * (w + 2 * halo) + (x + halo)) *
         16;
}

inline size_t plain_index(int n, int c, int y, int x, int ct, int h, int w, int halo) {
  return (((size_t)n * ct + c) * (h + 2 * halo) + (y + halo)) * (w + 2 * halo) + (x + halo);
}
