#pragma once
// Camera augmentation (BRIEF.md §1): rescaling that scales the intrinsics, crops that shift
// the principal point, mirroring with cx' = W - cx. Depth is resampled with nearest neighbours
// so that no depth is invented across edges. And colour augmentation, which leaves depth and
// camera alone.
#include <random>

#include "data/sample.h"

namespace camdepth::data {

// A sample of exactly `size`: rescaled by a random factor in [min_scale, max_scale] times the
// smallest factor that covers `size`, then cropped at a random position.
Sample random_crop(const Sample& s, cv::Size size, double min_scale, double max_scale,
                   std::mt19937_64& rng);
Sample rescale(const Sample& s, double factor);
Sample crop(const Sample& s, cv::Rect r);
Sample mirror(const Sample& s);

// Factors on an image's brightness, its contrast about its mean luminance, and its saturation
// about each pixel's luminance (0: grey); 1 leaves each as it is.
struct ColourJitter {
  double brightness = 1, contrast = 1, saturation = 1;
};
// The ranges random_colour_jitter draws from, log-uniformly. Renders tie colour to distance
// (saturated packs and bins near, pale walls far), and a network trained on them reads a real
// photograph's saturation and contrast as depth; these ranges cover what real cameras and
// scenes differ by, so that only geometry and texture stay cues.
constexpr double kMinBrightness = 0.6, kMaxBrightness = 1.5;
constexpr double kMinContrast = 0.6, kMaxContrast = 1.5;
constexpr double kMinSaturation = 0.3, kMaxSaturation = 1.8;
ColourJitter random_colour_jitter(std::mt19937_64& rng);
// Applied in that order, in linear proportion to the 8-bit values, clamped to [0, 255].
Sample jitter_colour(const Sample& s, const ColourJitter& j);

}  // namespace camdepth::data
