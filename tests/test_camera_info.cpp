// camdepth-client --camera-info: the calibration files ROS and OpenCV write, read into
// camdepth's convention, and every malformed file refused with a message that says why.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "client/camera_info.h"

namespace camdepth::cli {
namespace {

namespace fs = std::filesystem;

class CameraInfo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("camdepth-camera-info-" +
            std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  // The message read_camera_info throws for text, or "" when it reads it.
  std::string refusal(const std::string& text) {
    try {
      read_camera_info(write("bad.yaml", text));
      return "";
    } catch (const std::runtime_error& e) {
      return e.what();
    }
  }

 private:
  fs::path dir_;
};

void expect_camera(const CalibratedCamera& c, double fx, double fy, double cx, double cy, int w,
                   int h) {
  EXPECT_DOUBLE_EQ(c.k.fx, fx);
  EXPECT_DOUBLE_EQ(c.k.fy, fy);
  EXPECT_DOUBLE_EQ(c.k.cx, cx);
  EXPECT_DOUBLE_EQ(c.k.cy, cy);
  EXPECT_EQ(c.width, w);
  EXPECT_EQ(c.height, h);
}

TEST_F(CameraInfo, RosCalibrationFileCentresPixelsAtHalf) {
  const std::string path = write("ros1.yaml", R"(image_width: 640
image_height: 480
camera_name: head_camera   # a comment
camera_matrix:
  rows: 3
  cols: 3
  data: [525.0, 0.0, 319.5, 0.0, 526.0, 239.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.1, -0.2, 0.0, 0.0, 0.0]
)");
  expect_camera(read_camera_info(path), 525, 526, 320, 240, 640, 480);
}

TEST_F(CameraInfo, RosMessagesWithUpperAndLowerCaseK) {
  expect_camera(read_camera_info(write("ros2.yaml", R"(header:
  stamp: {sec: 0, nanosec: 0}
  frame_id: camera_color_optical_frame
height: 720
width: 1280
distortion_model: plumb_bob
d: [0.0, 0.0, 0.0, 0.0, 0.0]
k: [910.2, 0.0, 641.1, 0.0, 909.8, 362.5, 0.0, 0.0, 1.0]
)")),
                910.2, 909.8, 641.6, 363.0, 1280, 720);
  expect_camera(read_camera_info(write("ros1-message.yaml", R"(height: 480
width: 640
K:
- 500
- 0
- 319.5
- 0
- 500
- 239.5
- 0
- 0
- 1
)")),
                500, 500, 320, 240, 640, 480);
}

TEST_F(CameraInfo, OpenCvYamlXmlAndJson) {
  expect_camera(read_camera_info(write("opencv.yml", R"(%YAML:1.0
---
image_width: 752
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 4.5865e+02, 0., 367.215, 0., 457.296, 248.375,
       0., 0., 1. ]
)")),
                458.65, 457.296, 367.715, 248.875, 752, 480);
  expect_camera(read_camera_info(write("opencv.xml", R"(<?xml version="1.0"?>
<opencv_storage>
<imageWidth>640</imageWidth>
<imageHeight>480</imageHeight>
<cameraMatrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    600. 0. 320. 0. 601. 240. 0. 0. 1.</data></cameraMatrix>
</opencv_storage>
)")),
                600, 601, 320.5, 240.5, 640, 480);
  expect_camera(read_camera_info(write("opencv.json", R"({
    "width": 640,
    "height": 480,
    "camera_matrix": {"type_id": "opencv-matrix", "rows": 3, "cols": 3, "dt": "f",
                      "data": [570.3, 0.0, 319.5, 0.0, 570.3, 239.5, 0.0, 0.0, 1.0]}
})")),
                570.3, 570.3, 320, 240, 640, 480);
}

TEST_F(CameraInfo, TheImageSizeIsOptional) {
  expect_camera(read_camera_info(write("k.yaml", "K: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n")), 500,
                500, 320.5, 240.5, 0, 0);
}

TEST_F(CameraInfo, MalformedFilesSayWhatIsWrong) {
  const std::string k = "[500, 0, 320, 0, 500, 240, 0, 0, 1]";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"image_width: 640\n", "no 3x3 camera matrix"},
      {"", "the top level is not a map"},
      {"- 1\n- 2\n", "the top level is not a map"},
      {"K: [500, 0, 320, 0, 500, 240, 0, 0]\n", "8 values, not the 9"},
      {"camera_matrix:\n  rows: 1\n  cols: 9\n  data: " + k + "\n", "declared 1x9, not 3x3"},
      {"camera_matrix:\n  rows: 1000000000\n  cols: 1\n  data: [1, 2, 3]\n", "not 3x3"},
      {"camera_matrix:\n  rows: 3\n  cols: 3\n", "camera_matrix: no data"},
      {"K: [500, 0, 320, 0, abc, 240, 0, 0, 1]\n", "\"abc\" is not a finite number"},
      {"K: [500, 0, 320, 0, .nan, 240, 0, 0, 1]\n", "not a finite number"},
      {"K: [500, 0, 320, 0, 500, 240, 0, 0, 2]\n", "not a pinhole camera matrix"},
      {"K: [0, 0, 0, 0, 0, 0, 0, 0, 1]\n", "no positive focal lengths"},
      {"K: " + k + "\nwidth: 640.5\n", "width: 640.5 is not an image size"},
      {"K: " + k + "\nheight: -480\n", "is not an image size"},
      {"K: {a: 1}\n", "K: no data"},
      {"K: [500, 0, 320\n", "not a YAML, XML or JSON calibration file (line"},
      {"{\"K\": [500, 0, 320,}", "not a YAML, XML or JSON calibration file"},
      {"{\"K\": [500, 0, \"320\", 0, 500, 240, 0, 0, 1]}", "K: not a number"},
      {"<opencv_storage><K>1 2", "not well-formed XML"},
      {"<opencv_storage><K><rows>2</rows><data>1</data></K></opencv_storage>", "declared 2x?"},
      {"K: " + k + "\n\x01", "not a text file (not UTF-8 text)"},
      {std::string("K: \0", 4), "not a text file (it holds NUL bytes)"},
      {"K: \xff\xfe\n", "not UTF-8 text"},
      {std::string(2 << 20, '#'), "over 1 MiB"},
      {std::string(3000, '['), "not a YAML, XML or JSON calibration file"},
  };
  for (const auto& [text, message] : cases)
    EXPECT_NE(refusal(text).find(message), std::string::npos)
        << "input: " << text.substr(0, 60) << "\nmessage: " << refusal(text);
  EXPECT_NE(refusal("x").find("the top level is not a map"), std::string::npos);
  try {
    read_camera_info((fs::path(CAMDEPTH_SOURCE_DIR) / "no" / "such.yaml").string());
    ADD_FAILURE() << "a missing file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
  }
}

// What the fuzzers found in OpenCV's parser (a loop for ever among them) is refused or read,
// in bounded time, now that OpenCV does not parse these files.
TEST_F(CameraInfo, EveryFuzzingFindingIsReadOrRefused) {
  size_t files = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(
           fs::path(CAMDEPTH_SOURCE_DIR) / "tests" / "fuzz" / "corpus" / "camera_info")) {
    ++files;
    try {
      const CalibratedCamera c = read_camera_info(e.path().string());
      EXPECT_GT(c.k.fx, 0) << e.path();
      EXPECT_EQ(e.path().filename().string().rfind("regression-", 0), std::string::npos)
          << e.path() << " was found malformed but is read";
    } catch (const std::runtime_error& error) {
      EXPECT_NE(std::string(error.what()).find(e.path().string()), std::string::npos);
    }
  }
  EXPECT_GE(files, 10u);
}

TEST(IntrinsicsFor, ScaledForAResizeAndRefusedForAnyOtherSize) {
  const CalibratedCamera c{{1000, 1002, 640, 360}, 1280, 720};
  auto expect = [](const CameraIntrinsics& k, double fx, double fy, double cx, double cy) {
    EXPECT_DOUBLE_EQ(k.fx, fx);
    EXPECT_DOUBLE_EQ(k.fy, fy);
    EXPECT_DOUBLE_EQ(k.cx, cx);
    EXPECT_DOUBLE_EQ(k.cy, cy);
  };
  expect(intrinsics_for(c, 1280, 720), 1000, 1002, 640, 360);
  expect(intrinsics_for(c, 0, 0), 1000, 1002, 640, 360);  // a format without a readable header
  expect(intrinsics_for(c, 640, 360), 500, 501, 320, 180);
  // 1280 / 1.5 rounds: each axis keeps its own ratio.
  expect(intrinsics_for(c, 853, 480), 1000 * 853 / 1280.0, 1002 * 480 / 720.0, 640 * 853 / 1280.0,
         240);
  expect(intrinsics_for({{500, 500, 320, 240}, 0, 0}, 1920, 1080), 500, 500, 320, 240);
  for (const auto& [w, h] : {std::pair{640, 480}, {720, 1280}, {1280, 700}}) {
    try {
      intrinsics_for(c, w, h);
      ADD_FAILURE() << w << "x" << h << " got intrinsics";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("the camera info is for 1280x720"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace camdepth::cli
