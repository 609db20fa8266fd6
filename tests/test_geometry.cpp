// Intrinsics bookkeeping: resizing to the working resolution, padding to the size multiple
// and sampling the outputs back must keep every output aligned with the original pixels.
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "engine/camera.h"
#include "engine/error.h"
#include "tests/testutil.h"

namespace camdepth::test {
namespace {

TEST(Geometry, LongestSideScalesIntrinsicsAndPadsRightAndBottom) {
  const Geometry g = plan_geometry(640, 480, {500, 510, 330.5, 250}, {320, 0, 0}, 32);
  EXPECT_EQ(g.valid_width, 320);
  EXPECT_EQ(g.valid_height, 240);
  EXPECT_EQ(g.padded_width, 320);
  EXPECT_EQ(g.padded_height, 256);
  EXPECT_DOUBLE_EQ(g.network_intrinsics.fx, 250);
  EXPECT_DOUBLE_EQ(g.network_intrinsics.fy, 255);
  EXPECT_DOUBLE_EQ(g.network_intrinsics.cx, 165.25);  // padding never moves the principal point
  EXPECT_DOUBLE_EQ(g.network_intrinsics.cy, 125);
}

TEST(Geometry, FixedSizeScalesEachAxisOnItsOwn) {
  const Geometry g = plan_geometry(1000, 500, {800, 800, 500, 250}, {0, 256, 192}, 32);
  EXPECT_EQ(g.valid_width, 256);
  EXPECT_EQ(g.valid_height, 192);
  EXPECT_DOUBLE_EQ(g.network_intrinsics.fx, 800 * 0.256);
  EXPECT_DOUBLE_EQ(g.network_intrinsics.fy, 800 * 0.384);
  EXPECT_DOUBLE_EQ(g.network_intrinsics.cx, 128);
  EXPECT_DOUBLE_EQ(g.network_intrinsics.cy, 96);
}

TEST(Geometry, ValidatesIntrinsicsAndSizes) {
  Limits l;
  EXPECT_THROW(validate_intrinsics({0, 1, 1, 1}, 10, 10, l), Error);
  EXPECT_THROW(validate_intrinsics({1, 1, NAN, 1}, 10, 10, l), Error);
  EXPECT_THROW(validate_intrinsics({1, 1, 1, 31}, 10, 10, l), Error);
  EXPECT_NO_THROW(validate_intrinsics({1, 1, -9, 19}, 10, 10, l));  // crops move it outside
  EXPECT_THROW(validate_image_size(0, 10, l), Error);
  l.max_pixels = 100;
  EXPECT_THROW(validate_image_size(11, 10, l), Error);
  EXPECT_NO_THROW(validate_image_size(10, 10, l));
}

// A stand-in for the network: its "prediction" at level resolution is the centred coordinate
// map cc of the network input. Sampled back with the engine's own scale and kernel, it must be
// the original image's cc map times the resize factor, pixel for pixel.
void check_round_trip(int w, int h, Intrinsics k, WorkingResolution res, int level_div) {
  const Geometry g = plan_geometry(w, h, k, res, 32);
  const int lw = g.padded_width / level_div, lh = g.padded_height / level_div;
  ref::Tensor stand_in(1, 2, lh, lw);
  for (int y = 0; y < lh; ++y)
    for (int x = 0; x < lw; ++x) {
      // Centre of level pixel (x, y) in continuous network-input coordinates.
      const double X = (x + 0.5) * g.padded_width / lw, Y = (y + 0.5) * g.padded_height / lh;
      stand_in.at(0, 0, y, x) = float((X - g.network_intrinsics.cx) / 320);
      stand_in.at(0, 1, y, x) = float((Y - g.network_intrinsics.cy) / 320);
    }
  const SampleScale s = output_sample_scale(g, lw, lh);
  const DeviceTensor src = upload(stand_in, Layout::kPlain, 0);
  cl::Buffer dst(device().context(), CL_MEM_WRITE_ONLY, size_t(2) * w * h * 4);
  enqueue_sample_output(device(), src, 0, 0, 2, float(s.x), float(s.y), false, false, dst, w, h);
  std::vector<float> got(size_t(2) * w * h);
  device().queue().enqueueReadBuffer(dst, CL_TRUE, 0, got.size() * 4, got.data());
  const double rx = double(g.valid_width) / w, ry = double(g.valid_height) / h;
  std::ostringstream what;
  what << w << "x" << h << " -> " << g.valid_width << "x" << g.valid_height << " padded "
       << g.padded_width << "x" << g.padded_height << " level 1/" << level_div << " c=(" << k.cx
       << "," << k.cy << ")";
  double worst = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const double sx = (u + 0.5) * s.x - 0.5, sy = (v + 0.5) * s.y - 0.5;
      if (sx < 0 || sy < 0 || sx > lw - 1 || sy > lh - 1) continue;  // clamped edge samples
      const double ccx = (u + 0.5 - k.cx) / 320, ccy = (v + 0.5 - k.cy) / 320;
      worst = std::max(worst, std::abs(got[size_t(v) * w + u] / rx - ccx));
      worst = std::max(worst, std::abs(got[size_t(w) * h + size_t(v) * w + u] / ry - ccy));
    }
  // 1e-4 of cc is 0.03 original pixels.
  EXPECT_LT(worst, 1e-4) << what.str();
}

TEST(Geometry, OutputsComeBackAlignedWithOriginalPixels) {
  check_round_trip(640, 480, {500, 500, 320, 240}, {320, 0, 0}, 2);    // shrink, 1/2 level
  check_round_trip(333, 217, {300, 290, 40.5, 190}, {320, 0, 0}, 2);   // odd, off-centre, padded
  check_round_trip(123, 77, {100, 100, 61, 38}, {320, 0, 0}, 8);       // upscale, coarse level
  check_round_trip(500, 200, {400, 400, 250, 100}, {0, 224, 224}, 2);  // aspect change
  check_round_trip(96, 64, {80, 80, 48, 32}, {0, 0, 0}, 1);            // native size
}

TEST(Geometry, HostResizeKeepsThePixelCentreConvention) {
  // A horizontal ramp whose value is the column: after the engine's resize, network pixel x
  // must hold the original coordinate of its centre, (x + 0.5) / s - 0.5.
  for (auto [w, vw] : {std::pair{200, 80}, {50, 130}}) {
    cv::Mat ramp(4, w, CV_8UC3);
    for (int x = 0; x < w; ++x) ramp.col(x).setTo(cv::Scalar::all(x));
    cv::Mat out;
    cv::resize(ramp, out, cv::Size(vw, 4), 0, 0, vw < w ? cv::INTER_AREA : cv::INTER_LINEAR);
    const double s = double(vw) / w;
    for (int x = 2; x < vw - 2; ++x)
      EXPECT_NEAR(out.at<cv::Vec3b>(1, x)[0], (x + 0.5) / s - 0.5, 1.0)
          << w << "->" << vw << " x=" << x;
  }
}

}  // namespace
}  // namespace camdepth::test
