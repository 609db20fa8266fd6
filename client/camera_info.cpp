#include "client/camera_info.h"

#include <yaml-cpp/yaml.h>

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <pugixml.hpp>
#include <sstream>
#include <vector>

namespace camdepth::cli {
namespace {

// A calibration file is a few hundred bytes; the limit bounds what a wrong file costs.
constexpr size_t kMaxFileBytes = 1 << 20;
constexpr int kMaxImageSide = 1 << 16;

const std::array<const char*, 5> kMatrixKeys = {"camera_matrix", "cameraMatrix", "K", "k",
                                                "intrinsics"};
const std::array<const char*, 3> kWidthKeys = {"image_width", "width", "imageWidth"};
const std::array<const char*, 3> kHeightKeys = {"image_height", "height", "imageHeight"};

// What a file says, whatever its format: the reader's errors name the key they are about.
struct Reading {
  std::optional<std::array<double, 9>> matrix;
  int width = 0, height = 0;
};

struct BadValue : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Numbers are read the same way in every format, without the locale: "600.", "5.7e2", "-0".
double number(const std::string& key, std::string text) {
  const size_t begin = text.find_first_not_of(" \t\r\n");
  const size_t end = text.find_last_not_of(" \t\r\n");
  text = begin == std::string::npos ? "" : text.substr(begin, end - begin + 1);
  if (!text.empty() && text[0] == '+') text.erase(0, 1);
  double v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v))
    throw BadValue(key + ": \"" + text.substr(0, 40) + "\" is not a finite number");
  return v;
}

int image_side(const std::string& key, const std::string& text) {
  const double v = number(key, text);
  if (v != std::floor(v) || v < 1 || v > kMaxImageSide)
    throw BadValue(key + ": " + text + " is not an image size in pixels");
  return static_cast<int>(v);
}

std::array<double, 9> nine_values(const std::string& key, const std::vector<std::string>& items) {
  if (items.size() != 9)
    throw BadValue(key + ": " + std::to_string(items.size()) +
                   " values, not the 9 of a 3x3 matrix");
  std::array<double, 9> v{};
  for (size_t i = 0; i < 9; ++i) v[i] = number(key, items[i]);
  return v;
}

// A matrix that declares its shape (OpenCV's rows/cols, ROS's) must declare 3x3.
void check_shape(const std::string& key, const std::optional<std::string>& rows,
                 const std::optional<std::string>& cols) {
  if ((rows && number(key + ".rows", *rows) != 3) || (cols && number(key + ".cols", *cols) != 3))
    throw BadValue(key + ": declared " + rows.value_or("?") + "x" + cols.value_or("?") +
                   ", not 3x3");
}

// The first of keys that lookup finds, with its name, through read.
template <typename Keys, typename Lookup, typename Read>
void first_of(const Keys& keys, Lookup lookup, Read read) {
  for (const char* key : keys)
    if (lookup(key)) return read(key);
}

// The reading of a tree of maps, lists and scalars (YAML and JSON alike) through Tree's
// has, child, is_map, scalar and items.
template <typename Tree>
Reading read_tree(const typename Tree::Node& root) {
  auto optional_scalar = [](const typename Tree::Node& m, const std::string& key) {
    return Tree::has(m, key) ? std::optional<std::string>(Tree::scalar(Tree::child(m, key), key))
                             : std::nullopt;
  };
  auto at_top = [&](const char* key) { return Tree::has(root, key); };
  Reading r;
  first_of(kMatrixKeys, at_top, [&](const std::string& key) {
    const auto& m = Tree::child(root, key);
    if (Tree::is_map(m)) {
      check_shape(key, optional_scalar(m, "rows"), optional_scalar(m, "cols"));
      if (!Tree::has(m, "data")) throw BadValue(key + ": no data");
      r.matrix = nine_values(key + ".data", Tree::items(Tree::child(m, "data"), key + ".data"));
    } else {
      r.matrix = nine_values(key, Tree::items(m, key));
    }
  });
  first_of(kWidthKeys, at_top, [&](const std::string& key) {
    r.width = image_side(key, Tree::scalar(Tree::child(root, key), key));
  });
  first_of(kHeightKeys, at_top, [&](const std::string& key) {
    r.height = image_side(key, Tree::scalar(Tree::child(root, key), key));
  });
  return r;
}

struct YamlTree {
  using Node = YAML::Node;
  static bool has(const Node& n, const std::string& key) { return bool(n[key]); }
  static Node child(const Node& n, const std::string& key) { return n[key]; }
  static bool is_map(const Node& n) { return n.IsMap(); }
  static std::string scalar(const Node& n, const std::string& key) {
    if (!n.IsScalar()) throw BadValue(key + ": not a single value");
    return n.Scalar();
  }
  // Only a list of nine is read item by item: a wrong count is refused by its size.
  static std::vector<std::string> items(const Node& n, const std::string& key) {
    if (!n.IsSequence()) throw BadValue(key + ": not a list of values");
    if (n.size() != 9) return std::vector<std::string>(n.size());
    std::vector<std::string> out;
    for (const Node& e : n) out.push_back(scalar(e, key));
    return out;
  }
};

struct JsonTree {
  using Node = nlohmann::json;
  static bool has(const Node& n, const std::string& key) { return n.contains(key); }
  static const Node& child(const Node& n, const std::string& key) { return n.at(key); }
  static bool is_map(const Node& n) { return n.is_object(); }
  static std::string scalar(const Node& n, const std::string& key) {
    if (!n.is_number()) throw BadValue(key + ": not a number");
    return n.dump();
  }
  static std::vector<std::string> items(const Node& n, const std::string& key) {
    if (!n.is_array()) throw BadValue(key + ": not an array of numbers");
    std::vector<std::string> out(n.size());
    if (n.size() == 9)
      for (size_t i = 0; i < 9; ++i) out[i] = scalar(n[i], key);
    return out;
  }
};

// ROS camera_info YAML (camera_calibration_parsers' files, CameraInfo messages) and OpenCV's
// YAML, read by yaml-cpp, the reader ROS itself uses for these files.
Reading read_yaml(std::string text) {
  // OpenCV writes "%YAML:1.0", which is not a YAML directive; the line carries nothing.
  if (text.rfind("%YAML:", 0) == 0) text.erase(0, text.find('\n'));
  const YAML::Node root = YAML::Load(text);
  if (!root.IsMap()) throw BadValue("the top level is not a map of keys");
  return read_tree<YamlTree>(root);
}

// OpenCV's JSON: {"camera_matrix": {"type_id": "opencv-matrix", "rows": 3, ..., "data": [...]}}.
Reading read_json(const std::string& text) {
  const nlohmann::json root = nlohmann::json::parse(text);
  if (!root.is_object()) throw BadValue("the top level is not an object");
  return read_tree<JsonTree>(root);
}

// OpenCV's XML: <opencv_storage><cameraMatrix type_id="opencv-matrix"><rows>3</rows>...
// <data>600. 0. 320. ...</data></cameraMatrix></opencv_storage>.
Reading read_xml(const std::string& text) {
  pugi::xml_document doc;
  const pugi::xml_parse_result parsed = doc.load_buffer(text.data(), text.size());
  if (!parsed) throw BadValue(std::string("not well-formed XML: ") + parsed.description());
  const pugi::xml_node root = doc.document_element();
  auto optional_text = [](const pugi::xml_node& n, const char* key) {
    const pugi::xml_node c = n.child(key);
    return c ? std::optional<std::string>(c.child_value()) : std::nullopt;
  };
  Reading r;
  first_of(
      kMatrixKeys, [&](const char* k) { return bool(root.child(k)); },
      [&](const std::string& key) {
        const pugi::xml_node m = root.child(key.c_str());
        check_shape(key, optional_text(m, "rows"), optional_text(m, "cols"));
        const pugi::xml_node data = m.child("data") ? m.child("data") : m;
        std::istringstream words(data.child_value());
        std::vector<std::string> items;
        for (std::string w; items.size() <= 9 && words >> w;) items.push_back(w);
        r.matrix = nine_values(key, items);
      });
  first_of(
      kWidthKeys, [&](const char* k) { return bool(root.child(k)); },
      [&](const std::string& key) { r.width = image_side(key, root.child_value(key.c_str())); });
  first_of(
      kHeightKeys, [&](const char* k) { return bool(root.child(k)); },
      [&](const std::string& key) { r.height = image_side(key, root.child_value(key.c_str())); });
  return r;
}

// Why text is not a text file, or "" when it is: UTF-8 without control characters other
// than tab, line feed and carriage return (overlong and surrogate forms are not looked for:
// the point is to refuse binary files with a message that says so).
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

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the camera info file");
  std::string text(kMaxFileBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<size_t>(in.gcount()));
  if (text.size() > kMaxFileBytes)
    throw std::runtime_error(path + ": over 1 MiB, not a calibration file");
  if (const std::string why = not_text(text); !why.empty())
    throw std::runtime_error(path + ": not a text file (" + why + ")");
  return text;
}

// The format from the text itself, since calibration files are named *.yaml, *.yml, *.xml,
// *.json and *.txt alike.
Reading read_any(const std::string& text) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{') return read_json(text);
  if (first != std::string::npos && text[first] == '<') return read_xml(text);
  return read_yaml(text);
}

}  // namespace

CalibratedCamera read_camera_info(const std::string& path) {
  const std::string text = read_text(path);
  Reading r;
  try {
    r = read_any(text);
  } catch (const BadValue& e) {
    throw std::runtime_error(path + ": " + e.what());
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": not a YAML, XML or JSON calibration file (line " +
                             std::to_string(e.mark.line + 1) + ": " + e.msg + ")");
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not a YAML, XML or JSON calibration file (" +
                             std::string(e.what()) + ")");
  }
  if (!r.matrix)
    throw std::runtime_error(path + ": no 3x3 camera matrix (camera_matrix, cameraMatrix, K or k)");
  const std::array<double, 9>& m = *r.matrix;
  if (m[3] != 0 || m[6] != 0 || m[7] != 0 || m[8] != 1)
    throw std::runtime_error(path + ": not a pinhole camera matrix (its last row is not 0 0 1)");
  // Calibration tools put pixel centres at integer coordinates; camdepth puts them at i + 0.5.
  CalibratedCamera c;
  c.k = {m[0], m[4], m[2] + 0.5, m[5] + 0.5};
  c.width = r.width;
  c.height = r.height;
  if (!(c.k.fx > 0) || !(c.k.fy > 0))
    throw std::runtime_error(path + ": the camera matrix has no positive focal lengths");
  return c;
}

CameraIntrinsics intrinsics_for(const CalibratedCamera& c, int width, int height) {
  if (c.width <= 0 || c.height <= 0 || width <= 0 || height <= 0) return c.k;
  if (width == c.width && height == c.height) return c.k;
  const double sx = static_cast<double>(width) / c.width;
  const double sy = static_cast<double>(height) / c.height;
  const std::string sizes = std::to_string(width) + "x" + std::to_string(height) +
                            " but the camera info is for " + std::to_string(c.width) + "x" +
                            std::to_string(c.height);
  if (std::abs(sx / sy - 1) > 0.01)
    throw std::runtime_error("the image is " + sizes +
                             " and not a resize of it; give this image's intrinsics");
  // camdepth's pixel edges are at integers, so a resize scales every coordinate alike.
  return {c.k.fx * sx, c.k.fy * sy, c.k.cx * sx, c.k.cy * sy};
}

}  // namespace camdepth::cli
