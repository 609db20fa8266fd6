// camdepth's 16-bit PNG writer against OpenCV's decoder: exact values, every level, odd sizes.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "engine/error.h"
#include "io/png.h"

namespace camdepth::io {
namespace {

cv::Mat random_map(std::mt19937& rng, int rows, int cols, int channels) {
  cv::Mat m(rows, cols, CV_16UC(channels));
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols * channels; ++x) m.ptr<uint16_t>(y)[x] = uint16_t(rng());
  return m;
}

TEST(Png16, DecodesToTheSameValues) {
  std::mt19937 rng(17);
  for (int level : {0, 1, 6, 9})
    for (int channels : {1, 3}) {
      const int rows = 1 + int(rng() % 37), cols = 1 + int(rng() % 53);
      const cv::Mat m = random_map(rng, rows, cols, channels);
      const std::string png = encode_png16(m, level);
      cv::Mat back = cv::imdecode(std::vector<uchar>(png.begin(), png.end()), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(back.empty()) << "level " << level << " channels " << channels;
      if (channels == 3) cv::cvtColor(back, back, cv::COLOR_BGR2RGB);  // the file is RGB
      ASSERT_EQ(back.type(), m.type());
      EXPECT_EQ(cv::norm(back, m, cv::NORM_INF), 0)
          << "level " << level << " " << cols << "x" << rows << "x" << channels;
    }
}

TEST(Png16, CompressesSmoothMapsAboveLevelZero) {
  cv::Mat m(64, 64, CV_16UC1);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) m.at<uint16_t>(y, x) = uint16_t(100 * y);
  EXPECT_LT(encode_png16(m, 6).size(), encode_png16(m, 0).size() / 4);
}

TEST(Png16, RejectsWhatItCannotWrite) {
  EXPECT_THROW(encode_png16(cv::Mat(4, 4, CV_8UC1), 0), Error);
  EXPECT_THROW(encode_png16(cv::Mat(4, 4, CV_16UC2), 0), Error);
  EXPECT_THROW(encode_png16(cv::Mat(), 0), Error);
  EXPECT_THROW(encode_png16(cv::Mat(4, 4, CV_16UC1), 10), Error);
}

}  // namespace
}  // namespace camdepth::io
