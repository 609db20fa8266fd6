#pragma once
// Camera intrinsics and the bookkeeping that keeps them true when an image is resized to the
// network's working resolution and padded to its size multiple. Continuous pixel coordinates:
// pixel i covers [i, i+1) and has its centre at i + 0.5, so a resize by s scales fx and cx by s.
#include <cstdint>
#include <string>

namespace camdepth {

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double mean_focal() const { return 0.5 * (fx + fy); }
};

struct Limits {
  int64_t max_pixels = 25'000'000;  // per input image: a 24-megapixel photograph
  int max_side = 16384;
  // The principal point may lie outside the image (crops), but not absurdly far: within
  // [-k*W, (1+k)*W] with this k.
  double principal_point_margin = 1.0;
};

// Throws kInvalidArgument with a message naming the bad value.
void validate_image_size(int width, int height, const Limits& limits);
void validate_intrinsics(const Intrinsics& k, int width, int height, const Limits& limits);

struct WorkingResolution {
  int longest_side = 0;                   // > 0: scale so that the longest side has this length
  int fixed_width = 0, fixed_height = 0;  // > 0: resize to exactly this size
};

// Where an input image lands in the network input.
struct Geometry {
  int image_width = 0, image_height = 0;    // as given
  int valid_width = 0, valid_height = 0;    // after resizing: the part of the input holding image
  int padded_width = 0, padded_height = 0;  // network input, padded right and bottom
  Intrinsics image_intrinsics;              // as given
  Intrinsics network_intrinsics;            // scaled to the valid region (padding moves nothing)
};

// Output pixel u of the image samples a prediction of level_w x level_h (covering the padded
// network input) at (u + 0.5) * scale_x - 0.5: undoing the resize and cropping the padding.
struct SampleScale {
  double x = 1, y = 1;
};
SampleScale output_sample_scale(const Geometry& g, int level_w, int level_h);

Geometry plan_geometry(int width, int height, const Intrinsics& k, const WorkingResolution& res,
                       int size_multiple);

}  // namespace camdepth
