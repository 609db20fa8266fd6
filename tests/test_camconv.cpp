// CAM-Conv maps against their definition (BRIEF.md §1): the closed form at full resolution,
// and at each feature level the full-resolution maps resized with bilinear align_corners=True.
#include <cmath>
#include <sstream>

#include "tests/testutil.h"

namespace camdepth::test {
namespace {

// Closed form of the six maps at full resolution, per sample.
ref::Tensor closed_form(const std::vector<Intrinsics>& k, int w, int h) {
  ref::Tensor t(int(k.size()), 6, h, w);
  for (size_t n = 0; n < k.size(); ++n)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int i = int(n);
        t.at(i, 0, y, x) = float(double(x) / (w - 1) * 2 - 1);
        t.at(i, 1, y, x) = float(double(y) / (h - 1) * 2 - 1);
        t.at(i, 2, y, x) = float(std::atan((x - k[n].cx + 0.5) / k[n].fx));
        t.at(i, 3, y, x) = float(std::atan((y - k[n].cy + 0.5) / k[n].fy));
        t.at(i, 4, y, x) = float((x - k[n].cx + 0.5) / 320);
        t.at(i, 5, y, x) = float((y - k[n].cy + 0.5) / 320);
      }
  return t;
}

const std::vector<Intrinsics> kCameras = {
    {100, 100, 128, 96},   // centred
    {72, 128, 30.5, 170},  // fx != fy, principal point far off-centre
    {300, 250, -20, 210},  // principal point outside the image
};

std::string name(int w, int h, int lw, int lh) {
  std::ostringstream o;
  o << "full " << w << "x" << h << " level " << lw << "x" << lh;
  return o.str();
}

TEST(CamConvMaps, ReferenceEqualsClosedFormAtFullResolution) {
  const int w = 256, h = 192;
  const ref::Tensor want = closed_form(kCameras, w, h);
  ref::Tensor got(3, 6, h, w);
  ref::camconv_maps(kCameras, w, h, ref::whole(got));
  expect_close(got.data, want.data, 1e-6f, 1e-6f, name(w, h, w, h));
}

TEST(CamConvMaps, ReferenceEqualsResizedFullMapsAtEveryLevel) {
  for (auto [w, h] : {std::pair{256, 192}, {192, 256}, {224, 224}, {320, 96}}) {
    const ref::Tensor full = closed_form(kCameras, w, h);
    for (int level = 1; level <= 6; ++level) {
      const int lw = std::max(1, w >> level), lh = std::max(1, h >> level);
      ref::Tensor want(3, 6, lh, lw), got(3, 6, lh, lw);
      ref::resize_bilinear(ref::whole(full), /*align_corners=*/true, ref::whole(want));
      ref::camconv_maps(kCameras, w, h, ref::whole(got));
      expect_close(got.data, want.data, 2e-6f, 1e-5f, name(w, h, lw, lh));
    }
  }
}

TEST(CamConvMaps, DeviceMatchesReference) {
  for (auto [w, h] : {std::pair{256, 192}, {224, 224}, {96, 320}}) {
    std::vector<cl_float4> ks;
    for (const Intrinsics& k : kCameras)
      ks.push_back({{float(k.fx), float(k.fy), float(k.cx), float(k.cy)}});
    cl::Buffer dk(device().context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                  ks.size() * sizeof(cl_float4), ks.data());
    for (int level = 0; level <= 5; ++level) {
      const int lw = w >> level, lh = h >> level;
      ref::Tensor want(3, 6, lh, lw);
      ref::camconv_maps(kCameras, w, h, ref::whole(want));
      // The maps go into block 1 of a three-block concat, as in the network.
      const DeviceTensor out = alloc(3, 6, lh, lw, Layout::kBlocked16, 1, 1, 3);
      const cl::Buffer scratch(device().context(), CL_MEM_READ_WRITE, camconv_scratch_bytes(out));
      enqueue_camconv_maps(device(), dk, w, h, scratch, out);
      const ref::Tensor got = download(out, 16);
      std::vector<float> maps, padding;
      for (int n = 0; n < 3; ++n)
        for (int c = 0; c < 16; ++c)
          for (int y = 0; y < lh; ++y)
            for (int x = 0; x < lw; ++x) (c < 6 ? maps : padding).push_back(got.at(n, c, y, x));
      expect_close(maps, want.data, 1e-5f, 1e-5f, name(w, h, lw, lh));
      for (float v : padding)
        ASSERT_EQ(v, 0.f) << "padding lanes must be zero, " << name(w, h, lw, lh);
    }
  }
}

TEST(CamConvMaps, EachSampleUsesItsOwnIntrinsics) {
  // Two samples with different cameras in one batch must differ exactly where the maps do.
  const std::vector<Intrinsics> k = {{100, 100, 64, 48}, {50, 80, 10, 90}};
  ref::Tensor got(2, 6, 12, 16);
  ref::camconv_maps(k, 128, 96, ref::whole(got));
  for (int c = 2; c < 6; ++c) EXPECT_NE(got.at(0, c, 5, 5), got.at(1, c, 5, 5)) << "channel " << c;
  for (int c = 0; c < 2; ++c) EXPECT_EQ(got.at(0, c, 5, 5), got.at(1, c, 5, 5)) << "channel " << c;
}

}  // namespace
}  // namespace camdepth::test
