#include "data/render/texture.h"

#include <array>
#include <cmath>
#include <cstdint>

namespace camdepth::render {
namespace {

double hash(int64_t x, int64_t y) {
  uint64_t h = uint64_t(x) * 0x9E3779B185EBCA87ull ^ uint64_t(y) * 0xC2B2AE3D27D4EB4Full;
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return double(h & 0xFFFFFF) / double(0xFFFFFF);
}

double smooth_noise(double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = int64_t(fx), iy = int64_t(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const double a = hash(ix, iy), b = hash(ix + 1, iy), c = hash(ix, iy + 1),
               d = hash(ix + 1, iy + 1);
  return (a * (1 - tx) + b * tx) * (1 - ty) + (c * (1 - tx) + d * tx) * ty;
}

Vec3 mix(const Vec3& a, const Vec3& b, double t) { return a * (1 - t) + b * t; }

double srgb_to_linear(int v) {
  static const std::array<double, 256> table = [] {
    std::array<double, 256> t{};
    for (int i = 0; i < 256; ++i) {
      const double c = i / 255.0;
      t[size_t(i)] = c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    }
    return t;
  }();
  return table[size_t(v)];
}

}  // namespace

Vec3 sample_image(const cv::Mat& image, double u, double v) {
  const int w = image.cols, h = image.rows;
  const double x = (u - std::floor(u)) * w - 0.5, y = (1 - (v - std::floor(v))) * h - 0.5;
  const double fx = std::floor(x), fy = std::floor(y), tx = x - fx, ty = y - fy;
  auto at = [&](int xi, int yi) {
    const cv::Vec3b& p = image.at<cv::Vec3b>(((yi % h) + h) % h, ((xi % w) + w) % w);
    return Vec3{srgb_to_linear(p[0]), srgb_to_linear(p[1]), srgb_to_linear(p[2])};
  };
  const int ix = int(fx), iy = int(fy);
  return mix(mix(at(ix, iy), at(ix + 1, iy), tx), mix(at(ix, iy + 1), at(ix + 1, iy + 1), tx), ty);
}

double value_noise(double x, double y, int octaves) {
  double sum = 0, amp = 0.5, norm = 0;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * smooth_noise(x, y);
    norm += amp;
    x *= 2.03;
    y *= 2.03;
    amp *= 0.5;
  }
  return sum / norm;
}

Vec3 texture(const Material& m, const Vec3& p, const Vec3& n, const double* uv) {
  if (m.pattern == Pattern::kImage && m.image && uv) return sample_image(*m.image, uv[0], uv[1]);
  // Project onto the plane facing the dominant normal axis.
  double u, v;
  if (std::abs(n.y) > std::abs(n.x) && std::abs(n.y) > std::abs(n.z)) {
    u = p.x;
    v = p.z;
  } else if (std::abs(n.x) > std::abs(n.z)) {
    u = p.z;
    v = p.y;
  } else {
    u = p.x;
    v = p.y;
  }
  if (m.pattern == Pattern::kImage && m.image)
    return sample_image(*m.image, u / m.scale, v / (m.scale_v > 0 ? m.scale_v : m.scale));
  u /= m.scale;
  v /= m.scale;
  switch (m.pattern) {
    case Pattern::kImage:  // an image that did not load: its colour
      return m.base;
    case Pattern::kSolid:
      return mix(m.base, m.second, 0.15 * value_noise(u * 4, v * 4, 2));
    case Pattern::kChecker:
      return ((int64_t(std::floor(u)) + int64_t(std::floor(v))) & 1) ? m.base : m.second;
    case Pattern::kStripes:
      return mix(m.base, m.second, 0.5 + 0.5 * std::tanh(3 * std::sin(u * 2 * M_PI)));
    case Pattern::kTiles: {
      const double gu = u - std::floor(u), gv = v - std::floor(v);
      const bool grout = gu < 0.04 || gv < 0.04;
      const double shade = 0.85 + 0.3 * hash(int64_t(std::floor(u)), int64_t(std::floor(v)));
      return grout ? m.second * 0.6 : m.base * shade;
    }
    case Pattern::kNoise:
      return mix(m.base, m.second, value_noise(u * 3, v * 3, 4));
    case Pattern::kWood: {
      // Planks along u, rings perturbed by noise.
      const double plank = std::floor(v * 2);
      const double ring = std::sin((u * 0.5 + value_noise(u * 0.7, v * 6 + plank * 7, 3) * 3) * 12);
      const double seam = (v * 2 - plank) < 0.03 ? 0.6 : 1.0;
      return mix(m.base, m.second, 0.5 + 0.5 * ring) *
             (seam * (0.9 + 0.2 * hash(int64_t(plank), 3)));
    }
  }
  return m.base;
}

}  // namespace camdepth::render
