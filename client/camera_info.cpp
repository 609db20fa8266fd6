#include "client/camera_info.h"

#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>
#include <vector>

namespace camdepth::cli {
namespace {

// The nine values of a 3x3 camera matrix in a node: an opencv-matrix, a ROS {rows, cols, data}
// map, or a plain sequence.
bool matrix_values(const cv::FileNode& n, std::vector<double>& v) {
  if (n.empty()) return false;
  if (n.isMap() && !n["data"].empty() && n["dt"].empty()) return matrix_values(n["data"], v);
  if (n.isMap()) {
    // A matrix that declares itself larger than 3x3 would be allocated before it is read
    // (fuzz_camera_info: "rows" of a few bytes asked for gigabytes).
    if (!n["rows"].isInt() || !n["cols"].isInt()) return false;
    const int rows = n["rows"], cols = n["cols"];
    if (rows < 1 || rows > 9 || cols < 1 || cols > 9 || rows * cols != 9) return false;
    cv::Mat m;
    n >> m;
    if (m.total() != 9) return false;
    m.convertTo(m, CV_64F);
    v.assign(m.begin<double>(), m.end<double>());
    return true;
  }
  if (!n.isSeq() || n.size() != 9) return false;
  v.clear();
  for (const cv::FileNode& e : n) v.push_back(e.real());
  return true;
}

// Why text is not a text file, or "" when it is: UTF-8 without control characters other
// than tab, line feed and carriage return (overlong and surrogate forms are not looked for:
// the point is to keep binary bytes from OpenCV).
std::string not_text(const std::string& s) {
  if (s.find('\0') != std::string::npos) return "it holds NUL bytes";
  for (size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    size_t continuation = 0;
    if (c < 0x80) {
      if (c < 0x20 && c != '\t' && c != '\n' && c != '\r') return "not UTF-8 text";
    } else if (c >= 0xc2 && c <= 0xdf) {
      continuation = 1;
    } else if (c >= 0xe0 && c <= 0xef) {
      continuation = 2;
    } else if (c >= 0xf0 && c <= 0xf4) {
      continuation = 3;
    } else {
      return "not UTF-8 text";
    }
    for (; continuation > 0; --continuation)
      if (++i >= s.size() || (static_cast<unsigned char>(s[i]) & 0xc0) != 0x80)
        return "not UTF-8 text";
  }
  return "";
}

int first_int(const cv::FileStorage& fs, std::initializer_list<const char*> keys) {
  for (const char* k : keys)
    if (!fs[k].empty() && fs[k].isInt()) return static_cast<int>(fs[k]);
  return 0;
}

}  // namespace

CalibratedCamera read_camera_info(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the camera info file");
  std::stringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  // Calibration files are text. OpenCV 4.6 reads a memory buffer up to its first NUL and then
  // past it, and loops for ever on some bytes that are not UTF-8 (both found by
  // fuzz_camera_info), so only UTF-8 text reaches it.
  if (const std::string why = not_text(text); !why.empty())
    throw std::runtime_error(path + ": not a text file (" + why + ")");
  const bool xml = text.find("<?xml") != std::string::npos;
  const bool json_text = !text.empty() && text.find_first_not_of(" \t\r\n") != std::string::npos &&
                         text[text.find_first_not_of(" \t\r\n")] == '{';
  int flags = cv::FileStorage::READ | cv::FileStorage::MEMORY;
  if (!xml && !json_text) {
    // ROS files are plain YAML; OpenCV's reader wants its directive first.
    if (text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n" + text;
    flags |= cv::FileStorage::FORMAT_YAML;
  }
  cv::FileStorage fs;
  try {
    fs.open(text, flags);
  } catch (const std::exception& e) {  // cv::Exception, and std::length_error (fuzz_camera_info)
    throw std::runtime_error(path + ": not a YAML, XML or JSON calibration file");
  }
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot parse the camera info file");
  std::vector<double> m;
  bool found = false;
  CalibratedCamera c;
  try {  // OpenCV throws on nodes that parse but do not hold what they say (rows x cols)
    for (const char* key : {"camera_matrix", "cameraMatrix", "K", "k", "intrinsics"})
      if (matrix_values(fs[key], m)) {
        found = true;
        break;
      }
    c.width = first_int(fs, {"image_width", "width", "imageWidth"});
    c.height = first_int(fs, {"image_height", "height", "imageHeight"});
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": a malformed matrix or value: " + e.err);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": a malformed matrix or value: " + e.what());
  }
  if (!found)
    throw std::runtime_error(path + ": no 3x3 camera matrix (camera_matrix, cameraMatrix, K or k)");
  // Calibration tools put pixel centres at integer coordinates; camdepth puts them at i + 0.5.
  c.k = {m[0], m[4], m[2] + 0.5, m[5] + 0.5};
  if (!(c.k.fx > 0) || !(c.k.fy > 0))
    throw std::runtime_error(path + ": the camera matrix has no positive focal lengths");
  return c;
}

}  // namespace camdepth::cli
