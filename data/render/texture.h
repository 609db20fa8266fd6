#pragma once
// Surface textures: procedural patterns and tiled images, evaluated at a mesh's texture
// coordinates where it has them, else at a world position with a planar projection chosen by
// the surface normal.
#include "data/render/scene.h"

namespace camdepth::render {

Vec3 texture(const Material& m, const Vec3& p, const Vec3& n, const double* uv = nullptr);
double value_noise(double x, double y, int octaves);  // fractal noise in [0, 1]
// An 8-bit sRGB image as linear RGB at texture coordinates (u, v), tiled, bilinear; v = 0 is
// the bottom row, as in OBJ.
Vec3 sample_image(const cv::Mat& image, double u, double v);

}  // namespace camdepth::render
