#pragma once
// Procedural surface textures, evaluated at a world position with a planar projection
// chosen by the surface normal.
#include "data/render/scene.h"

namespace camdepth::render {

Vec3 texture(const Material& m, const Vec3& p, const Vec3& n);
double value_noise(double x, double y, int octaves);  // fractal noise in [0, 1]

}  // namespace camdepth::render
