// The renderer, the data set readers (on fixtures made here), camera augmentation and the
// evaluation metrics.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "data/augment.h"
#include "data/generic.h"
#include "data/render/catalog.h"
#include "data/render/raytrace.h"
#include "data/synth.h"
#include "engine/error.h"
#include "engine/hash.h"
#include "eval/metrics.h"

namespace camdepth::data {
namespace {

namespace fs = std::filesystem;

Camera camera(int w, int h, double f) { return {{w, h}, {f, f, w / 2.0, h / 2.0}}; }

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("camdepth-data-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST(Renderer, IsDeterministicAndGivesValidMaps) {
  SynthOptions o;
  const SynthView a = render_sample(7, 0, camera(64, 48, 50), o);
  const SynthView b = render_sample(7, 0, camera(64, 48, 50), o);
  EXPECT_EQ(cv::norm(a.sample.rgb, b.sample.rgb, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(a.sample.depth, b.sample.depth, cv::NORM_INF), 0);
  const cv::Mat valid = valid_mask(a.sample.depth);
  EXPECT_GT(cv::countNonZero(valid), 64 * 48 * 9 / 10)
      << "indoor views hit a surface almost everywhere";
  double lo, hi;
  cv::minMaxLoc(a.sample.depth, &lo, &hi, nullptr, nullptr, valid);
  EXPECT_GT(lo, 0.05);
  EXPECT_LT(hi, 20);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      if (!valid.at<uint8_t>(y, x)) continue;
      const cv::Vec3f n = a.normals.at<cv::Vec3f>(y, x);
      ASSERT_NEAR(cv::norm(n), 1.0, 1e-4);
    }
  // Another scene looks different.
  EXPECT_GT(cv::norm(render_sample(8, 0, camera(64, 48, 50), o).sample.depth, a.sample.depth), 1.0);
}

// The colours exactly and the depth to 0.1 mm, in one number.
uint64_t fingerprint(const SynthView& v) {
  std::string bytes;
  for (auto it = v.sample.rgb.begin<cv::Vec3b>(); it != v.sample.rgb.end<cv::Vec3b>(); ++it)
    for (int c = 0; c < 3; ++c) bytes += static_cast<char>((*it)[c]);
  for (auto it = v.sample.depth.begin<float>(); it != v.sample.depth.end<float>(); ++it) {
    const auto tenth_mm = uint32_t(std::lround(std::max(0.f, *it) * 1e4f));
    for (int b = 0; b < 4; ++b) bytes += static_cast<char>((tenth_mm >> (8 * b)) & 0xff);
  }
  return fnv1a(bytes);
}

// A seed is a data set: the same images whichever compiler built the renderer (CI builds the
// Release tree with GCC and the sanitizer tree with clang, which order the operands of an
// expression differently, so two random draws in one expression would make other rooms).
// A deliberate change to the renderer updates these numbers.
TEST(Renderer, ASeedRendersTheSameImagesWhicheverCompilerBuiltIt) {
  SynthOptions o;  // sensor effects on: noise, blur, JPEG
  o.close_views = 0.5;
  const Camera cam{{40, 30}, {30, 31, 19.5, 15.5}};
  EXPECT_EQ(fingerprint(render_sample(424242, 0, cam, o)), 17232159500062526138u);
  EXPECT_EQ(fingerprint(render_sample(424243, 1, cam, o)), 6412787626933707424u);
  EXPECT_EQ(fingerprint(render_panorama_sample(5, 0, cam, 64, o)), 12471904461558449000u);
  if (!render::FurnitureCatalog::installed()) {
    GTEST_SKIP() << "sweethome3d-furniture is not installed: furnished rooms not checked";
  }
  o.furnished = 1;
  EXPECT_EQ(fingerprint(render_sample(99000299, 0, cam, o)), 6696318747546808330u);  // a window
  EXPECT_EQ(fingerprint(render_sample(99000301, 1, cam, o)), 5613917024827517577u);
  o.shelf_views = 1;  // picking bins: leaning books, packs and cans
  o.bins = 1;
  EXPECT_EQ(fingerprint(render_sample(99000302, 0, cam, o)), 668220181020053840u);
}

TEST(Renderer, SameViewpointThroughDifferentCamerasAgrees) {
  // The centre ray is the same for every centred camera: its depth must not change with f.
  SynthOptions o;
  o.sensor_effects = false;
  const SynthView wide = render_sample(11, 2, camera(65, 49, 30), o);
  const SynthView tele = render_sample(11, 2, camera(65, 49, 120), o);
  EXPECT_NEAR(wide.sample.depth.at<float>(24, 32), tele.sample.depth.at<float>(24, 32), 1e-4);
  // Pixel u of a camera with f sees the same ray as pixel cx + (u - cx) * 4 with 4 f.
  for (int du : {-4, -2, 2, 4}) {
    const float a = wide.sample.depth.at<float>(24, 32 + du);
    const float b = tele.sample.depth.at<float>(24, 32 + 4 * du);
    EXPECT_NEAR(a, b, 1e-3 * a) << "du=" << du;
  }
}

double median_valid(const cv::Mat& depth) {
  std::vector<float> v;
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x)
      if (depth.at<float>(y, x) > 0) v.push_back(depth.at<float>(y, x));
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Close views look at furniture from arm's length: their median depth is far below that of
// views across the room.
TEST(Renderer, CloseViewsAreNearAndOnlyWhereAskedFor) {
  SynthOptions room, close;
  room.sensor_effects = close.sensor_effects = false;
  close.close_views = 1;
  std::vector<double> room_medians, close_medians;
  for (int scene = 0; scene < 12; ++scene) {
    room_medians.push_back(
        median_valid(render_sample(300 + scene, 0, camera(48, 36, 40), room).sample.depth));
    close_medians.push_back(
        median_valid(render_sample(300 + scene, 0, camera(48, 36, 40), close).sample.depth));
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  EXPECT_LT(median(close_medians), 1.3);
  EXPECT_GT(median(room_medians), 1.8);
  EXPECT_LT(median(close_medians), median(room_medians) / 1.5);
}

TEST(Specs, NamesAreWhatComesBeforeTheFirstEqualsOutsideTheQuery) {
  using P = std::pair<std::string, std::string>;
  EXPECT_EQ(split_named_spec("sun3d=generic:/d?prefix=a"), P("sun3d", "generic:/d?prefix=a"));
  EXPECT_EQ(split_named_spec("renders: furnished, 30%=synth:?seed=1"),
            P("renders: furnished, 30%", "synth:?seed=1"));
  EXPECT_EQ(split_named_spec("generic:/d?prefix=a"), P("", "generic:/d?prefix=a"));
  EXPECT_EQ(split_named_spec("generic:/d"), P("", "generic:/d"));
}

TEST(Renderer, SpecOptionsAreChecked) {
  EXPECT_DOUBLE_EQ(synth_options({{"close", "0.25"}}, "render:").close_views, 0.25);
  EXPECT_EQ(synth_options({{"spp", "3"}}, "render:").render.samples_per_axis, 3);
  for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
           {"close", "1.5"}, {"close", "-0.1"}, {"close", "some"}, {"spp", "0"}, {"spp", "2.5"}})
    EXPECT_THROW(synth_options({{key, value}}, "render:?" + key + "=" + value), Error)
        << key << "=" << value;
}

TEST(Renderer, PanoramaPathGivesZDepthOfTheSameScene) {
  SynthOptions o;
  o.sensor_effects = false;
  const Camera cam = camera(64, 48, 40);
  const SynthView direct = render_sample(5, 1, cam, o);
  const SynthView pano = render_panorama_sample(5, 1, cam, 2048, o);
  std::vector<double> ratios;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      const float a = direct.sample.depth.at<float>(y, x), b = pano.sample.depth.at<float>(y, x);
      if (a > 0 && b > 0) ratios.push_back(b / a);
    }
  ASSERT_GT(ratios.size(), 2000u);
  std::sort(ratios.begin(), ratios.end());
  EXPECT_NEAR(ratios[ratios.size() / 2], 1.0, 0.01) << "ray distance must be converted to z-depth";
}

TEST_F(TempDir, GenericLayoutRoundTrips) {
  const SynthView v = render_sample(3, 0, camera(40, 30, 33), {});
  write_generic(dir_.string(), v.sample, v.normals, {});
  const auto ds = open_dataset("generic:" + dir_.string());
  ASSERT_EQ(ds->size(), 1u);
  const Sample s = ds->get(0);
  EXPECT_EQ(cv::norm(s.rgb, v.sample.rgb, cv::NORM_INF), 0);
  EXPECT_LE(cv::norm(s.depth, v.sample.depth, cv::NORM_INF), 0.0006);  // millimetre PNG
  EXPECT_DOUBLE_EQ(s.k.fx, 33);
  EXPECT_DOUBLE_EQ(s.k.cy, 15);
}

void write_u16(const fs::path& p, int w, int h, uint16_t value, uint16_t corner) {
  cv::Mat d(h, w, CV_16U, cv::Scalar(value));
  d.at<uint16_t>(0, 0) = corner;
  fs::create_directories(p.parent_path());
  ASSERT_TRUE(cv::imwrite(p.string(), d));
}

void write_rgb(const fs::path& p, int w, int h) {
  fs::create_directories(p.parent_path());
  ASSERT_TRUE(cv::imwrite(p.string(), cv::Mat(h, w, CV_8UC3, cv::Scalar(10, 20, 30))));
}

TEST_F(TempDir, KittiReaderUsesCalibrationAndScale) {
  const std::string drive = "2011_09_26_drive_0001_sync";
  write_u16(dir_ / "train" / drive / "proj_depth/groundtruth/image_02/0000000005.png", 24, 10, 2560,
            0);
  write_rgb(dir_ / "2011_09_26" / drive / "image_02/data/0000000005.png", 24, 10);
  std::ofstream(dir_ / "2011_09_26/calib_cam_to_cam.txt")
      << "calib_time: x\nP_rect_02: 721.5 0 609.5 44.8 0 721.6 172.8 0.2 0 0 1 0.003\n";
  const auto ds = open_dataset("kitti:" + dir_.string());
  ASSERT_EQ(ds->size(), 1u);
  const Sample s = ds->get(0);
  EXPECT_FLOAT_EQ(s.depth.at<float>(5, 5), 10.f);  // 2560 / 256
  EXPECT_FLOAT_EQ(s.depth.at<float>(0, 0), 0.f);   // 0 is invalid
  EXPECT_DOUBLE_EQ(s.k.fx, 721.5);
  EXPECT_DOUBLE_EQ(s.k.fy, 721.6);
  EXPECT_DOUBLE_EQ(s.k.cx, 609.5);
  EXPECT_DOUBLE_EQ(s.k.cy, 172.8);
}

TEST_F(TempDir, NyuReaderReadsMillimetres) {
  write_rgb(dir_ / "bedroom_0001/rgb_00042.jpg", 16, 12);
  write_u16(dir_ / "bedroom_0001/sync_depth_00042.png", 16, 12, 2500, 0);
  const auto ds = open_dataset("nyu:" + dir_.string());
  ASSERT_EQ(ds->size(), 1u);
  const Sample s = ds->get(0);
  EXPECT_FLOAT_EQ(s.depth.at<float>(3, 3), 2.5f);
  EXPECT_FLOAT_EQ(s.depth.at<float>(0, 0), 0.f);
  EXPECT_NEAR(s.k.fx, 518.86, 0.01);
}

TEST_F(TempDir, TumReaderAssociatesTimestamps) {
  const fs::path seq = dir_ / "rgbd_dataset_freiburg1_xyz";
  write_rgb(seq / "rgb/1.000000.png", 16, 12);
  write_rgb(seq / "rgb/2.000000.png", 16, 12);
  write_u16(seq / "depth/1.010000.png", 16, 12, 10000, 0);
  write_u16(seq / "depth/2.500000.png", 16, 12, 5000, 0);
  std::ofstream(seq / "rgb.txt")
      << "# color images\n1.000000 rgb/1.000000.png\n2.000000 rgb/2.000000.png\n";
  std::ofstream(seq / "depth.txt")
      << "# depth maps\n1.010000 depth/1.010000.png\n2.500000 depth/2.500000.png\n";
  const auto ds = open_dataset("tum:" + seq.string());
  ASSERT_EQ(ds->size(), 1u) << "the second frame has no depth within 20 ms";
  const Sample s = ds->get(0);
  EXPECT_FLOAT_EQ(s.depth.at<float>(2, 2), 2.f);  // 10000 / 5000
  EXPECT_DOUBLE_EQ(s.k.fx, 517.3);                // Freiburg 1
}

TEST_F(TempDir, Stanford2d3dsPanoramasBecomePerspectiveViews) {
  write_rgb(dir_ / "area_1/pano/rgb/camera_a_office_1_frame_equirectangular_domain_rgb.png", 256,
            128);
  write_u16(dir_ / "area_1/pano/depth/camera_a_office_1_frame_equirectangular_domain_depth.png",
            256, 128, 1024, 65535);
  const auto ds = open_dataset("2d3ds:" + dir_.string() + "?views=3&sizes=32x24&f=20,20");
  ASSERT_EQ(ds->size(), 3u);
  const Sample s = ds->get(1);
  EXPECT_EQ(s.rgb.size(), cv::Size(32, 24));
  EXPECT_DOUBLE_EQ(s.k.fx, 20);
  // Distance 2 m everywhere: the centre pixel's z-depth is 2 m, the corners' less.
  EXPECT_NEAR(s.depth.at<float>(12, 16), 2.0, 0.01);
  EXPECT_LT(s.depth.at<float>(0, 0), 1.9f);
}

TEST_F(TempDir, GenericPrefixSelectsOneSequence) {
  for (const char* name : {"frag1_a", "frag1_b", "frag2_a"}) {
    write_rgb(dir_ / "rgb" / (std::string(name) + ".png"), 8, 6);
    write_u16(dir_ / "depth" / (std::string(name) + ".png"), 8, 6, 1000, 0);
  }
  std::ofstream(dir_ / "intrinsics.json") << R"({"fx": 5, "fy": 5, "cx": 4, "cy": 3})";
  EXPECT_EQ(open_dataset("generic:" + dir_.string())->size(), 3u);
  const auto frag1 = open_dataset("generic:" + dir_.string() + "?prefix=frag1_");
  ASSERT_EQ(frag1->size(), 2u);
  EXPECT_EQ(frag1->get(1).name, "frag1_b");
  EXPECT_EQ(open_dataset("generic:" + dir_.string() + "?prefix=frag2_")->size(), 1u);
  EXPECT_THROW(open_dataset("generic:" + dir_.string() + "?prefix=frag3_"), Error);
  EXPECT_THROW(open_dataset("generic:" + dir_.string() + "?views=2"), Error);
}

TEST_F(TempDir, ReadersRejectBadInput) {
  EXPECT_THROW(open_dataset("generic:" + (dir_ / "missing").string()), Error);
  EXPECT_THROW(open_dataset("nyu:" + dir_.string()), Error);  // no pairs
  EXPECT_THROW(open_dataset("nope"), Error);
  EXPECT_THROW(open_dataset("synth:?f=abc"), Error);
  EXPECT_THROW(open_dataset("synth:?hfov=10,200"), Error);
  write_rgb(dir_ / "g/rgb/a.png", 8, 8);
  write_u16(dir_ / "g/depth/a.png", 9, 8, 1000, 0);
  std::ofstream(dir_ / "g/intrinsics.json") << R"({"fx": 5, "fy": 5, "cx": 4, "cy": 4})";
  const auto ds = open_dataset("generic:" + (dir_ / "g").string());
  EXPECT_THROW(ds->get(0), Error) << "depth and image sizes differ";
}

TEST(Augment, CropMirrorAndRescaleKeepIntrinsicsTrue) {
  Sample s;
  s.rgb = cv::Mat(40, 60, CV_8UC3, cv::Scalar(1, 2, 3));
  s.depth = cv::Mat(40, 60, CV_32F, cv::Scalar(2));
  s.k = {50, 52, 25, 22};
  const Sample c = crop(s, {10, 5, 30, 20});
  EXPECT_DOUBLE_EQ(c.k.cx, 15);
  EXPECT_DOUBLE_EQ(c.k.cy, 17);
  const Sample m = mirror(s);
  EXPECT_DOUBLE_EQ(m.k.cx, 35);
  EXPECT_DOUBLE_EQ(mirror(m).k.cx, 25);
  const Sample r = rescale(s, 0.5);
  EXPECT_EQ(r.rgb.size(), cv::Size(30, 20));
  EXPECT_DOUBLE_EQ(r.k.fx, 25);
  EXPECT_DOUBLE_EQ(r.k.cx, 12.5);
  std::mt19937_64 rng(1);
  const Sample rc = random_crop(s, {32, 32}, 1.0, 1.3, rng);
  EXPECT_EQ(rc.rgb.size(), cv::Size(32, 32));
  EXPECT_EQ(rc.depth.size(), cv::Size(32, 32));
}

// Each factor against the formula it stands for, on an image with a colour of each kind;
// depth and camera pass through untouched.
TEST(Augment, ColourJitterScalesBrightnessContrastAndSaturation) {
  Sample s;
  s.rgb = cv::Mat(2, 3, CV_8UC3);
  const cv::Vec3b colours[6] = {{200, 40, 10}, {10, 180, 60}, {30, 30, 220},
                                {90, 90, 90},  {250, 250, 5}, {0, 0, 0}};
  for (int i = 0; i < 6; ++i) s.rgb.at<cv::Vec3b>(i / 3, i % 3) = colours[i];
  s.depth = cv::Mat(2, 3, CV_32F, cv::Scalar(1.5));
  s.k = {3, 3, 1.5, 1};
  auto luma = [](cv::Vec3b p) { return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]; };
  double mean = 0;
  for (const auto& c : colours) mean += luma(c) / 6;

  const Sample same = jitter_colour(s, {});
  EXPECT_EQ(cv::norm(same.rgb, s.rgb, cv::NORM_INF), 0) << "factors of 1 changed the image";
  const Sample grey = jitter_colour(s, {1, 1, 0});
  const Sample flat = jitter_colour(s, {1, 0, 1});
  const Sample bright = jitter_colour(s, {1.5, 1, 1});
  for (int i = 0; i < 6; ++i) {
    const cv::Vec3b g = grey.rgb.at<cv::Vec3b>(i / 3, i % 3);
    const cv::Vec3b f = flat.rgb.at<cv::Vec3b>(i / 3, i % 3);
    const cv::Vec3b b = bright.rgb.at<cv::Vec3b>(i / 3, i % 3);
    for (int ch = 0; ch < 3; ++ch) {
      EXPECT_NEAR(g[ch], luma(colours[i]), 0.51) << "saturation 0 is the luma, pixel " << i;
      EXPECT_NEAR(f[ch], mean, 0.51) << "contrast 0 is the mean luma, pixel " << i;
      EXPECT_NEAR(b[ch], std::min(255.0, 1.5 * colours[i][ch]), 0.51) << "pixel " << i;
    }
  }
  EXPECT_EQ(s.rgb.at<cv::Vec3b>(0, 0), colours[0]) << "the input was written to";
  const Sample vivid = jitter_colour(s, {1, 1, 1.5});
  const cv::Vec3b v = vivid.rgb.at<cv::Vec3b>(0, 1);  // (10, 180, 60), luma ~115.5
  const double y = luma(colours[1]);
  for (int ch = 0; ch < 3; ++ch)
    EXPECT_NEAR(v[ch], std::clamp(y + 1.5 * (colours[1][ch] - y), 0.0, 255.0), 0.51);
  EXPECT_EQ(cv::norm(vivid.depth, s.depth, cv::NORM_INF), 0);
  EXPECT_DOUBLE_EQ(vivid.k.fx, 3);
  EXPECT_DOUBLE_EQ(vivid.k.cx, 1.5);
  s.rgb = cv::Mat(2, 3, CV_8UC1, cv::Scalar(7));
  EXPECT_THROW(jitter_colour(s, {}), Error) << "not 8-bit RGB";
}

TEST(Augment, RandomColourJitterSpansItsRanges) {
  std::mt19937_64 rng(3);
  double lo[3] = {9, 9, 9}, hi[3] = {0, 0, 0};
  for (int i = 0; i < 500; ++i) {
    const ColourJitter j = random_colour_jitter(rng);
    const double f[3] = {j.brightness, j.contrast, j.saturation};
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], f[k]), hi[k] = std::max(hi[k], f[k]);
  }
  const double min[3] = {kMinBrightness, kMinContrast, kMinSaturation};
  const double max[3] = {kMaxBrightness, kMaxContrast, kMaxSaturation};
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(lo[k], min[k]);
    EXPECT_LE(hi[k], max[k]);
    EXPECT_LT(lo[k], min[k] * 1.05) << "factor " << k << " never reaches its low end";
    EXPECT_GT(hi[k], max[k] / 1.05) << "factor " << k << " never reaches its high end";
  }
}

TEST(Metrics, PerfectScaledAndShiftedPredictions) {
  cv::Mat gt(10, 10, CV_32F);
  cv::randu(gt, 1, 5);
  gt.at<float>(0, 0) = 0;  // invalid
  eval::Protocol p;
  eval::Metrics m;
  ASSERT_TRUE(eval::image_metrics(gt.clone(), gt, p, m));
  EXPECT_NEAR(m.abs_rel, 0, 1e-7);
  EXPECT_NEAR(m.rmse, 0, 1e-6);
  EXPECT_DOUBLE_EQ(m.d1, 1);
  EXPECT_EQ(m.pixels, 99);
  cv::Mat twice = gt * 2;
  ASSERT_TRUE(eval::image_metrics(twice, gt, p, m));
  EXPECT_NEAR(m.abs_rel, 1, 1e-6);
  EXPECT_DOUBLE_EQ(m.d1, 0);
  EXPECT_NEAR(m.sc_inv, 0, 1e-6) << "the scale-invariant error ignores a global scale";
  EXPECT_NEAR(m.rmse_log, std::log(2.0), 1e-6);
  eval::Accumulator acc;
  acc.add("a", m);
  ASSERT_TRUE(eval::image_metrics(gt.clone(), gt, p, m));
  acc.add("b", m);
  EXPECT_NEAR(acc.overall().abs_rel, 0.5, 1e-6);
  EXPECT_NE(eval::markdown_table(acc).find("| a |"), std::string::npos);
  p.min_depth = 10;
  EXPECT_FALSE(eval::image_metrics(gt, gt, p, m)) << "nothing in range";
}

TEST(Metrics, MedianOfValidDepthIgnoresInvalidPixelsAndTheRange) {
  cv::Mat gt = (cv::Mat_<float>(1, 7) << 0, 1, 2, 3, 4, 50, 0);
  eval::Protocol p;
  p.max_depth = 10;
  EXPECT_FLOAT_EQ(eval::median_valid_depth(gt, p), 3.f);  // of 1, 2, 3, 4
  p.min_depth = 2.5;
  EXPECT_FLOAT_EQ(eval::median_valid_depth(gt, p), 4.f);  // of 3, 4
  EXPECT_EQ(eval::median_valid_depth(cv::Mat::zeros(2, 2, CV_32F), p), 0);
}

}  // namespace
}  // namespace camdepth::data
