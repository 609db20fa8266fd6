#include "engine/reference_ops.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

namespace camdepth::ref {

float activate(float v, Activation a, float slope) {
  switch (a) {
    case Activation::kNone:
      return v;
    case Activation::kRelu:
      return v > 0 ? v : 0;
    case Activation::kLeakyRelu:
      return v > 0 ? v : slope * v;
    case Activation::kElu:
      return v > 0 ? v : std::expm1(v);
    case Activation::kRelu6:
      return std::min(std::max(v, 0.f), 6.f);
  }
  return v;
}

void depthwise_conv2d(ConstSlice in, const float* weight, const float* bias, int kernel, int stride,
                      Padding pad, Activation act, float slope, Slice out) {
  const Tensor& src = *in.t;
  for (int n = 0; n < src.n; ++n)
    for (int c = 0; c < in.channels; ++c)
      for (int oy = 0; oy < out.t->h; ++oy)
        for (int ox = 0; ox < out.t->w; ++ox) {
          double acc = bias[c];
          for (int ky = 0; ky < kernel; ++ky) {
            const int iy = oy * stride + ky - pad.top;
            if (iy < 0 || iy >= src.h) continue;
            for (int kx = 0; kx < kernel; ++kx) {
              const int ix = ox * stride + kx - pad.left;
              if (ix < 0 || ix >= src.w) continue;
              acc += double(in.at(n, c, iy, ix)) * weight[(size_t(c) * kernel + ky) * kernel + kx];
            }
          }
          out.t->at(n, out.offset + c, oy, ox) = activate(float(acc), act, slope);
        }
}

void upsample_nearest(ConstSlice in, const ConstSlice* residual, Slice out) {
  const Tensor& src = *in.t;
  for (int n = 0; n < src.n; ++n)
    for (int c = 0; c < in.channels; ++c)
      for (int y = 0; y < out.t->h; ++y)
        for (int x = 0; x < out.t->w; ++x) {
          float v = in.at(n, c, y * src.h / out.t->h, x * src.w / out.t->w);
          if (residual) v += residual->at(n, c, y, x);
          out.t->at(n, out.offset + c, y, x) = v;
        }
}

void depth_heads(ConstSlice depth, std::optional<float> focal_normalization,
                 const std::vector<Intrinsics>& k, Slice out) {
  const Tensor& src = *depth.t;
  const int h = src.h, w = src.w;
  for (int n = 0; n < src.n; ++n) {
    const Intrinsics& ki = k[n];
    const float scale = focal_normalization ? float(*focal_normalization / ki.mean_focal()) : 1.f;
    // Metric depth for this camera, floored so that its logarithm and inverse stay finite.
    auto z = [&](int y, int x) {
      return std::max(depth.at(n, 0, std::clamp(y, 0, h - 1), std::clamp(x, 0, w - 1)),
                      kMinDepthHeadsInput) /
             scale;
    };
    auto point = [&](int y, int x, float p[3]) {
      const int cy = std::clamp(y, 0, h - 1), cx = std::clamp(x, 0, w - 1);
      const float d = z(cy, cx);
      p[0] = float((cx + 0.5 - ki.cx) / ki.fx) * d;
      p[1] = float((cy + 0.5 - ki.cy) / ki.fy) * d;
      p[2] = d;
    };
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float raw = depth.at(n, 0, y, x);
        const bool valid = raw > kMinDepthHeadsInput;
        float l[3], r[3], u[3], b[3];
        point(y, x - 1, l);
        point(y, x + 1, r);
        point(y - 1, x, u);
        point(y + 1, x, b);
        const float dx[3] = {r[0] - l[0], r[1] - l[1], r[2] - l[2]};
        const float dy[3] = {b[0] - u[0], b[1] - u[1], b[2] - u[2]};
        float nv[3] = {dy[1] * dx[2] - dy[2] * dx[1], dy[2] * dx[0] - dy[0] * dx[2],
                       dy[0] * dx[1] - dy[1] * dx[0]};
        const float len =
            std::max(std::sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]), 1e-12f);
        const float gx = std::log(z(y, x + 1)) - std::log(z(y, x - 1));
        const float gy = std::log(z(y + 1, x)) - std::log(z(y - 1, x));
        const float g = 0.5f * std::sqrt(gx * gx + gy * gy);
        out.t->at(n, out.offset + 0, y, x) = valid ? 1.f / z(y, x) : 0.f;
        out.t->at(n, out.offset + 1, y, x) = valid ? std::exp(-kDepthHeadsEdgeSharpness * g) : 0.f;
        for (int c = 0; c < 3; ++c) out.t->at(n, out.offset + 2 + c, y, x) = nv[c] / len;
      }
  }
}

void conv2d(ConstSlice in, const float* weight, const float* bias, int cout, int kernel, int stride,
            int pad, Activation act, float slope, const ConstSlice* residual, Slice out) {
  const Tensor& src = *in.t;
  for (int n = 0; n < src.n; ++n)
    for (int co = 0; co < cout; ++co)
      for (int oy = 0; oy < out.t->h; ++oy)
        for (int ox = 0; ox < out.t->w; ++ox) {
          double acc = bias ? bias[co] : 0.0;
          for (int ci = 0; ci < in.channels; ++ci)
            for (int ky = 0; ky < kernel; ++ky) {
              const int iy = oy * stride + ky - pad;
              if (iy < 0 || iy >= src.h) continue;
              for (int kx = 0; kx < kernel; ++kx) {
                const int ix = ox * stride + kx - pad;
                if (ix < 0 || ix >= src.w) continue;
                acc += double(in.at(n, ci, iy, ix)) *
                       weight[((size_t(co) * in.channels + ci) * kernel + ky) * kernel + kx];
              }
            }
          if (residual) acc += residual->at(n, co, oy, ox);
          out.t->at(n, out.offset + co, oy, ox) = activate(float(acc), act, slope);
        }
}

void deconv4x4s2(ConstSlice in, const float* weight, const float* bias, int cout, Activation act,
                 float slope, Slice out) {
  const Tensor& src = *in.t;
  for (int n = 0; n < src.n; ++n)
    for (int co = 0; co < cout; ++co)
      for (int oy = 0; oy < out.t->h; ++oy)
        for (int ox = 0; ox < out.t->w; ++ox) {
          double acc = bias ? bias[co] : 0.0;
          // oy = 2 * iy - 1 + ky
          for (int ky = 0; ky < 4; ++ky) {
            const int ty = oy + 1 - ky;
            if (ty < 0 || ty % 2 != 0 || ty / 2 >= src.h) continue;
            for (int kx = 0; kx < 4; ++kx) {
              const int tx = ox + 1 - kx;
              if (tx < 0 || tx % 2 != 0 || tx / 2 >= src.w) continue;
              for (int ci = 0; ci < in.channels; ++ci)
                acc += double(in.at(n, ci, ty / 2, tx / 2)) *
                       weight[((size_t(ci) * cout + co) * 4 + ky) * 4 + kx];
            }
          }
          out.t->at(n, out.offset + co, oy, ox) = activate(float(acc), act, slope);
        }
}

void maxpool3x3s2(ConstSlice in, Slice out) {
  const Tensor& src = *in.t;
  for (int n = 0; n < src.n; ++n)
    for (int c = 0; c < in.channels; ++c)
      for (int oy = 0; oy < out.t->h; ++oy)
        for (int ox = 0; ox < out.t->w; ++ox) {
          float m = -std::numeric_limits<float>::infinity();
          for (int ky = 0; ky < 3; ++ky)
            for (int kx = 0; kx < 3; ++kx) {
              const int iy = oy * 2 + ky - 1, ix = ox * 2 + kx - 1;
              if (iy >= 0 && iy < src.h && ix >= 0 && ix < src.w)
                m = std::max(m, in.at(n, c, iy, ix));
            }
          out.t->at(n, out.offset + c, oy, ox) = m;
        }
}

namespace {

// Source coordinate and neighbours of destination index d, PyTorch's bilinear convention.
struct Tap {
  int i0, i1;
  float t;
};
Tap source_tap(int d, int in_size, int out_size, bool align_corners) {
  float s;
  if (align_corners) {
    s = out_size > 1 ? float(d) * float(in_size - 1) / float(out_size - 1) : 0.f;
  } else {
    s = std::max((float(d) + 0.5f) * float(in_size) / float(out_size) - 0.5f, 0.f);
  }
  const int i0 = std::min(int(s), in_size - 1);
  return {i0, std::min(i0 + 1, in_size - 1), s - float(i0)};
}

float lerp2(ConstSlice in, int n, int c, const Tap& ty, const Tap& tx) {
  const float top = in.at(n, c, ty.i0, tx.i0) * (1 - tx.t) + in.at(n, c, ty.i0, tx.i1) * tx.t;
  const float bot = in.at(n, c, ty.i1, tx.i0) * (1 - tx.t) + in.at(n, c, ty.i1, tx.i1) * tx.t;
  return top * (1 - ty.t) + bot * ty.t;
}

// Full-resolution coordinate sampled by level index j (bilinear, align_corners=True).
double full_coordinate(int j, int level_size, int full_size) {
  return level_size > 1 ? double(j) * (full_size - 1) / (level_size - 1) : 0.0;
}

double interpolated_atan(double x_full, int full_size, double c, double f) {
  const int x0 = std::min(int(x_full), full_size - 1);
  const int x1 = std::min(x0 + 1, full_size - 1);
  const double t = x_full - x0;
  return (1 - t) * std::atan((x0 - c + 0.5) / f) + t * std::atan((x1 - c + 0.5) / f);
}

}  // namespace

void resize_bilinear(ConstSlice in, bool align_corners, Slice out) {
  const Tensor& src = *in.t;
  for (int n = 0; n < src.n; ++n)
    for (int c = 0; c < in.channels; ++c)
      for (int oy = 0; oy < out.t->h; ++oy) {
        const Tap ty = source_tap(oy, src.h, out.t->h, align_corners);
        for (int ox = 0; ox < out.t->w; ++ox) {
          const Tap tx = source_tap(ox, src.w, out.t->w, align_corners);
          out.t->at(n, out.offset + c, oy, ox) = lerp2(in, n, c, ty, tx);
        }
      }
}

void camconv_maps(const std::vector<Intrinsics>& k, int full_w, int full_h, Slice out) {
  Tensor& t = *out.t;
  for (int n = 0; n < t.n; ++n)
    for (int y = 0; y < t.h; ++y) {
      const double yf = full_coordinate(y, t.h, full_h);
      for (int x = 0; x < t.w; ++x) {
        const double xf = full_coordinate(x, t.w, full_w);
        const double v[6] = {
            xf / (full_w - 1) * 2 - 1,
            yf / (full_h - 1) * 2 - 1,
            interpolated_atan(xf, full_w, k[n].cx, k[n].fx),
            interpolated_atan(yf, full_h, k[n].cy, k[n].fy),
            (xf - k[n].cx + 0.5) / 320.0,
            (yf - k[n].cy + 0.5) / 320.0,
        };
        for (int c = 0; c < 6; ++c) t.at(n, out.offset + c, y, x) = float(v[c]);
      }
    }
}

void heads(ConstSlice raw, bool normals, std::optional<float> focal_normalization, bool softplus,
           const std::vector<Intrinsics>& k, Slice out) {
  const Tensor& src = *raw.t;
  for (int n = 0; n < src.n; ++n) {
    const float scale = focal_normalization ? float(*focal_normalization / k[n].mean_focal()) : 1.f;
    for (int y = 0; y < src.h; ++y)
      for (int x = 0; x < src.w; ++x) {
        float xi = raw.at(n, 0, y, x);
        if (softplus) xi = xi > 20.f ? xi : std::log1p(std::exp(xi));
        out.t->at(n, out.offset + 0, y, x) = xi * scale;
        out.t->at(n, out.offset + 1, y, x) = 1.f / (1.f + std::exp(-raw.at(n, 1, y, x)));
        if (!normals) continue;
        const float a = raw.at(n, 2, y, x), b = raw.at(n, 3, y, x), c = raw.at(n, 4, y, x);
        const float len = std::max(std::sqrt(a * a + b * b + c * c), 1e-12f);
        out.t->at(n, out.offset + 2, y, x) = a / len;
        out.t->at(n, out.offset + 3, y, x) = b / len;
        out.t->at(n, out.offset + 4, y, x) = c / len;
      }
  }
}

namespace {

std::array<float, 3> pixel_value(const uint8_t* p, const Architecture& arch) {
  std::array<float, 3> v{p[0] / 255.f, p[1] / 255.f, p[2] / 255.f};
  if (arch.input_colour == InputColour::kLuma) {
    const float y = kLumaWeights[0] * v[0] + kLumaWeights[1] * v[1] + kLumaWeights[2] * v[2];
    v = {y, y, y};
  }
  return v;
}

// The gain and offset that move one image's values to the architecture's standardization.
std::pair<float, float> standardization_affine(const uint8_t* image, size_t pixels,
                                               const Architecture& arch) {
  const int channels = arch.input_colour == InputColour::kLuma ? 1 : 3;
  double sum = 0, squares = 0;
  for (size_t i = 0; i < pixels; ++i) {
    const std::array<float, 3> v = pixel_value(image + i * 3, arch);
    for (int c = 0; c < channels; ++c) {
      sum += v[c];
      squares += double(v[c]) * v[c];
    }
  }
  const double count = double(pixels) * channels, mean = sum / count;
  const double spread = std::sqrt(std::max(squares / count - mean * mean, 0.0));
  const InputStandardization& z = *arch.input_standardization;
  const double gain = z.std / std::max(spread, double(kMinStandardizedSpread));
  return {float(gain), float(z.mean - gain * mean)};
}

}  // namespace

void input_convert(const uint8_t* rgb, int valid_w, int valid_h, const Architecture& arch,
                   Slice out) {
  Tensor& t = *out.t;
  const size_t pixels = size_t(valid_w) * valid_h;
  for (int n = 0; n < t.n; ++n) {
    const uint8_t* image = rgb + size_t(n) * pixels * 3;
    float gain = 1.f, offset = 0.f;
    if (arch.input_standardization)
      std::tie(gain, offset) = standardization_affine(image, pixels, arch);
    for (int y = 0; y < t.h; ++y)
      for (int x = 0; x < t.w; ++x) {
        std::array<float, 3> v{0.f, 0.f, 0.f};
        if (x < valid_w && y < valid_h) {
          v = pixel_value(image + (size_t(y) * valid_w + x) * 3, arch);
          for (int c = 0; c < 3; ++c)
            v[c] = (v[c] * gain + offset - arch.input_mean[c]) / arch.input_std[c];
        }
        for (int c = 0; c < 3; ++c) t.at(n, out.offset + c, y, x) = v[c];
      }
  }
}

void sample_output(ConstSlice pred, int n, int c0, int channels, float scale_x, float scale_y,
                   bool normalize, bool interleaved, int out_w, int out_h, float* dst) {
  const Tensor& src = *pred.t;
  auto tap = [](float s, int size) {
    s = std::max(s, 0.f);
    const int i0 = std::min(int(s), size - 1);
    return Tap{i0, std::min(i0 + 1, size - 1), s - float(i0)};
  };
  for (int v = 0; v < out_h; ++v) {
    const Tap ty = tap((v + 0.5f) * scale_y - 0.5f, src.h);
    for (int u = 0; u < out_w; ++u) {
      const Tap tx = tap((u + 0.5f) * scale_x - 0.5f, src.w);
      float s[3] = {0, 0, 0};
      for (int c = 0; c < channels; ++c) s[c] = lerp2(pred, n, c0 + c, ty, tx);
      if (normalize) {
        const float len = std::max(std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]), 1e-12f);
        for (float& x : s) x /= len;
      }
      const size_t pixel = size_t(v) * out_w + u, plane = size_t(out_h) * out_w;
      for (int c = 0; c < channels; ++c)
        dst[interleaved ? pixel * channels + c : c * plane + pixel] = s[c];
    }
  }
}

}  // namespace camdepth::ref
