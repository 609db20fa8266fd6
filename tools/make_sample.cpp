// Renders tools/data/sample.png: a 640x480 view of a textured room with a box, ray-cast with
// f = 500, cx = 320, cy = 240 (the intrinsics the README's example passes). Kept so the image
// can be remade; the renderer of the training data supersedes it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>

namespace {

struct Hit {
  double t = 1e30;
  double nx = 0, ny = 0, nz = 0;
  int material = -1;
};

// Axis-aligned box [lo, hi], seen from inside (room) or outside (furniture).
void box(const double o[3], const double d[3], const double lo[3], const double hi[3], bool inside,
         int material, Hit& best) {
  double tmin = -1e30, tmax = 1e30;
  int amin = 0, amax = 0;
  for (int a = 0; a < 3; ++a) {
    double t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > tmin) tmin = t0, amin = a;
    if (t1 < tmax) tmax = t1, amax = a;
  }
  if (tmin > tmax) return;
  const double t = inside ? tmax : tmin;
  const int axis = inside ? amax : amin;
  if (t <= 1e-6 || t >= best.t) return;
  best.t = t;
  best.nx = best.ny = best.nz = 0;
  const double s = (d[axis] > 0) == inside ? -1 : 1;
  (axis == 0 ? best.nx : axis == 1 ? best.ny : best.nz) = s;
  best.material = inside ? axis * 2 + (d[axis] > 0) : material;
}

}  // namespace

int main(int argc, char** argv) {
  const int w = 640, h = 480;
  const double f = 500, cx = 320, cy = 240;
  cv::Mat img(h, w, CV_8UC3);
  const double cam[3] = {0.3, 1.2, -2.0};  // x right, y up, z forward (metres)
  const double room_lo[3] = {-2.5, 0, -3}, room_hi[3] = {2.5, 2.8, 4.5};
  const double box_lo[3] = {-1.4, 0, 1.2}, box_hi[3] = {-0.4, 0.9, 2.4};
  const double table_lo[3] = {0.6, 0.7, 0.5}, table_hi[3] = {1.9, 0.78, 1.6};
  const double colours[][3] = {{0.75, 0.7, 0.6}, {0.6, 0.7, 0.75},  {0.55, 0.45, 0.35},
                               {0.9, 0.9, 0.88}, {0.7, 0.72, 0.7},  {0.8, 0.75, 0.7},
                               {0.8, 0.3, 0.2},  {0.35, 0.25, 0.15}};
  const double light[3] = {0.4, 0.8, -0.45};
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      double d[3] = {(u + 0.5 - cx) / f, -(v + 0.5 - cy) / f, 1.0};
      Hit hit;
      box(cam, d, room_lo, room_hi, true, 0, hit);
      box(cam, d, box_lo, box_hi, false, 6, hit);
      box(cam, d, table_lo, table_hi, false, 7, hit);
      const double p[3] = {cam[0] + hit.t * d[0], cam[1] + hit.t * d[1], cam[2] + hit.t * d[2]};
      const double* c = colours[hit.material];
      double tex = 1.0;
      if (hit.material == 2)
        tex = (int(std::floor(p[0] * 2) + std::floor(p[2] * 2)) & 1) ? 1.0 : 0.75;
      const double shade =
          0.35 + 0.65 * std::max(0.0, hit.nx * light[0] + hit.ny * light[1] + hit.nz * light[2]);
      const double fog = std::exp(-0.03 * hit.t);
      for (int ch = 0; ch < 3; ++ch)
        img.at<cv::Vec3b>(v, u)[2 - ch] =
            cv::saturate_cast<uchar>(255 * std::pow(c[ch] * tex * shade * fog, 1 / 2.2));
    }
  const char* out = argc > 1 ? argv[1] : "sample.png";
  if (!cv::imwrite(out, img)) return 1;
  std::printf("wrote %s\n", out);
  return 0;
}
