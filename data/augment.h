#pragma once
// Camera augmentation (BRIEF.md §1): rescaling that scales the intrinsics, crops that shift
// the principal point, mirroring with cx' = W - cx. Depth is resampled with nearest neighbours
// so that no depth is invented across edges.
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

}  // namespace camdepth::data
