#include "engine/camera.h"

#include <algorithm>
#include <cmath>

#include "engine/error.h"

namespace camdepth {
namespace {

[[noreturn]] void invalid(const std::string& m) { fail(ErrorKind::kInvalidArgument, m); }

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

int round_up(int v, int m) { return (v + m - 1) / m * m; }

}  // namespace

void validate_image_size(int width, int height, const Limits& limits) {
  if (width <= 0 || height <= 0) invalid("the image is empty");
  if (width > limits.max_side || height > limits.max_side)
    invalid("image " + std::to_string(width) + "x" + std::to_string(height) +
            " exceeds the maximum side of " + std::to_string(limits.max_side));
  if (static_cast<int64_t>(width) * height > limits.max_pixels)
    invalid("image " + std::to_string(width) + "x" + std::to_string(height) +
            " exceeds the maximum of " + std::to_string(limits.max_pixels) + " pixels");
}

void validate_intrinsics(const Intrinsics& k, int width, int height, const Limits& limits) {
  const struct {
    const char* name;
    double v;
  } all[] = {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}};
  for (const auto& p : all)
    if (!std::isfinite(p.v)) invalid(std::string(p.name) + " is not a finite number");
  if (k.fx <= 0 || k.fy <= 0)
    invalid("focal lengths must be > 0 pixels (fx=" + num(k.fx) + ", fy=" + num(k.fy) + ")");
  const double m = limits.principal_point_margin;
  if (k.cx < -m * width || k.cx > (1 + m) * width)
    invalid("cx=" + num(k.cx) + " is far outside the image width " + std::to_string(width));
  if (k.cy < -m * height || k.cy > (1 + m) * height)
    invalid("cy=" + num(k.cy) + " is far outside the image height " + std::to_string(height));
}

Geometry plan_geometry(int width, int height, const Intrinsics& k, const WorkingResolution& res,
                       int size_multiple) {
  Geometry g;
  g.image_width = width;
  g.image_height = height;
  g.image_intrinsics = k;
  if (res.fixed_width > 0 && res.fixed_height > 0) {
    g.valid_width = res.fixed_width;
    g.valid_height = res.fixed_height;
  } else if (res.longest_side > 0) {
    const double s = static_cast<double>(res.longest_side) / std::max(width, height);
    g.valid_width = std::max(1, static_cast<int>(std::lround(width * s)));
    g.valid_height = std::max(1, static_cast<int>(std::lround(height * s)));
  } else {
    g.valid_width = width;
    g.valid_height = height;
  }
  g.padded_width = round_up(g.valid_width, size_multiple);
  g.padded_height = round_up(g.valid_height, size_multiple);
  const double sx = static_cast<double>(g.valid_width) / width;
  const double sy = static_cast<double>(g.valid_height) / height;
  g.network_intrinsics = {k.fx * sx, k.fy * sy, k.cx * sx, k.cy * sy};
  return g;
}

SampleScale output_sample_scale(const Geometry& g, int level_w, int level_h) {
  return {double(g.valid_width) / g.image_width * level_w / g.padded_width,
          double(g.valid_height) / g.image_height * level_h / g.padded_height};
}

}  // namespace camdepth
