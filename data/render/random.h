#pragma once
// The draws scene generation makes, on one engine type so that a seed fixes a scene.
#include <random>

namespace camdepth::render {

using Rng = std::mt19937_64;

inline double uniform(Rng& r, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(r);
}
inline int pick(Rng& r, int n) { return std::uniform_int_distribution<int>(0, n - 1)(r); }
inline bool chance(Rng& r, double p) { return uniform(r, 0, 1) < p; }

}  // namespace camdepth::render
