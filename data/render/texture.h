#pragma once
// Surface textures: procedural patterns and tiled images, evaluated at a mesh's texture
// coordinates where it has them, else at a world position with a planar projection chosen by
// the surface normal.
#include "data/render/scene.h"

namespace camdepth::render {

Vec3 texture(const Material& m, const Vec3& p, const Vec3& n, const double* uv = nullptr);
double value_noise(double x, double y, int octaves);  // fractal noise in [0, 1]

}  // namespace camdepth::render
