#include "data/render/obj.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string_view>

namespace camdepth::render {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

// Splits a line into its keyword and the rest.
std::pair<std::string_view, std::string_view> keyword(std::string_view line) {
  line = trim(line);
  size_t end = 0;
  while (end < line.size() && !std::isspace(static_cast<unsigned char>(line[end]))) ++end;
  return {line.substr(0, end), trim(line.substr(end))};
}

template <typename F>
void for_each_line(const std::string& text, F&& f) {
  size_t start = 0, number = 1;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    f(std::string_view(text).substr(start, end - start), number++);
    start = end + 1;
  }
}

// Up to `n` finite numbers of a line; returns how many were read.
int numbers(std::string_view rest, double* out, int n) {
  const std::string copy(rest);
  const char* p = copy.c_str();
  int got = 0;
  while (got < n) {
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end == p || !std::isfinite(v)) break;  // "nan" and "inf" are no coordinates
    out[got++] = v;
    p = end;
  }
  return got;
}

std::string join(const std::string& folder, std::string_view name) {
  std::string n(name);
  for (char& c : n)
    if (c == '\\') c = '/';
  if (!n.empty() && n[0] == '/') return n;
  return folder.empty() ? n : folder + "/" + n;
}

// An OBJ index (1-based, negative: from the end) as a 0-based one; -1 when absent.
int resolve(std::string_view token, size_t count, size_t line, const char* what) {
  if (token.empty()) return -1;
  const std::string copy(token);
  char* end = nullptr;
  const long i = std::strtol(copy.c_str(), &end, 10);
  if (end == copy.c_str() || *end != '\0' || i == 0)
    throw std::runtime_error("OBJ line " + std::to_string(line) + ": bad " + what + " index '" +
                             copy + "'");
  const long r = i > 0 ? i - 1 : long(count) + i;
  if (r < 0 || size_t(r) >= count)
    throw std::runtime_error("OBJ line " + std::to_string(line) + ": " + what + " index " + copy +
                             " out of range");
  return int(r);
}

Mesh::Corner corner(std::string_view token, const Mesh& m, size_t line) {
  Mesh::Corner c;
  const size_t s1 = token.find('/');
  c.position = resolve(token.substr(0, s1), m.positions.size(), line, "vertex");
  if (c.position < 0) throw std::runtime_error("OBJ line " + std::to_string(line) + ": no vertex");
  if (s1 == std::string_view::npos) return c;
  const std::string_view rest = token.substr(s1 + 1);
  const size_t s2 = rest.find('/');
  c.uv = resolve(rest.substr(0, s2), m.uvs.size(), line, "texture");
  if (s2 != std::string_view::npos)
    c.normal = resolve(rest.substr(s2 + 1), m.normals.size(), line, "normal");
  return c;
}

Material neutral_material() {
  Material m;
  m.base = m.second = {0.6, 0.6, 0.6};
  return m;
}

}  // namespace

std::shared_ptr<const cv::Mat> decode_texture(const std::string& bytes) {
  const cv::Mat raw(1, int(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
  cv::Mat bgr = cv::imdecode(raw, cv::IMREAD_COLOR);
  if (bgr.empty()) return nullptr;
  auto rgb = std::make_shared<cv::Mat>();
  cv::cvtColor(bgr, *rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

void parse_mtl(const std::string& text, const std::string& folder, const FileReader& read,
               Mesh& mesh, std::map<std::string, int>& index) {
  std::map<std::string, std::shared_ptr<const cv::Mat>> textures;
  Material* current = nullptr;
  for_each_line(text, [&](std::string_view line, size_t) {
    const auto [key, rest] = keyword(line);
    if (key == "newmtl") {
      mesh.materials.push_back(neutral_material());
      index[std::string(rest)] = int(mesh.materials.size()) - 1;
      current = &mesh.materials.back();
      return;
    }
    if (!current) return;
    double v[3];
    if (key == "Kd" && numbers(rest, v, 3) == 3) {
      current->base = current->second = {v[0], v[1], v[2]};
    } else if (key == "Ks" && numbers(rest, v, 3) == 3) {
      current->specular = std::clamp((v[0] + v[1] + v[2]) / 3, 0.0, 1.0);
    } else if (key == "d" && numbers(rest, v, 1) == 1) {
      current->opacity = std::clamp(v[0], 0.0, 1.0);
    } else if (key == "Tr" && numbers(rest, v, 1) == 1) {
      current->opacity = 1 - std::clamp(v[0], 0.0, 1.0);
    } else if (key == "Ns" && numbers(rest, v, 1) == 1) {
      current->shininess = std::clamp(v[0], 1.0, 200.0);
    } else if (key == "map_Kd") {
      // Options (-s, -o, ...) may precede the file name; Sweet Home 3D writes the name alone.
      std::string_view name = rest;
      const size_t space = name.rfind(' ');
      if (name.substr(0, 1) == "-" && space != std::string_view::npos)
        name = name.substr(space + 1);
      const std::string path = join(folder, name);
      auto found = textures.find(path);
      if (found == textures.end()) {
        const std::optional<std::string> bytes = read(path);
        found = textures.emplace(path, bytes ? decode_texture(*bytes) : nullptr).first;
      }
      if (found->second) {
        current->pattern = Pattern::kImage;
        current->image = found->second;
      }
    }
  });
}

Mesh parse_obj(const std::string& text, const std::string& folder, const FileReader& read) {
  Mesh m;
  std::map<std::string, int> materials;
  int current = -1;
  auto default_material = [&] {
    if (current >= 0) return current;
    auto [it, added] = materials.emplace("", int(m.materials.size()));
    if (added) m.materials.push_back(neutral_material());
    return it->second;
  };
  std::vector<Mesh::Corner> polygon;
  for_each_line(text, [&](std::string_view line, size_t number) {
    const auto [key, rest] = keyword(line);
    double v[3];
    if (key == "v") {
      if (numbers(rest, v, 3) != 3)
        throw std::runtime_error("OBJ line " + std::to_string(number) + ": a vertex needs x y z");
      m.positions.push_back({float(v[0]), float(v[1]), float(v[2])});
    } else if (key == "vn") {
      if (numbers(rest, v, 3) != 3)
        throw std::runtime_error("OBJ line " + std::to_string(number) + ": a normal needs x y z");
      m.normals.push_back({float(v[0]), float(v[1]), float(v[2])});
    } else if (key == "vt") {
      const int got = numbers(rest, v, 2);
      if (got < 1)
        throw std::runtime_error("OBJ line " + std::to_string(number) +
                                 ": a texture vertex needs u");
      m.uvs.push_back({float(v[0]), got > 1 ? float(v[1]) : 0.f});
    } else if (key == "f") {
      polygon.clear();
      std::string_view tokens = rest;
      while (!tokens.empty()) {
        const auto [token, next] = keyword(tokens);
        polygon.push_back(corner(token, m, number));
        tokens = next;
      }
      if (polygon.size() < 3) return;  // points and lines have no surface
      const int material = default_material();
      for (size_t i = 1; i + 1 < polygon.size(); ++i)
        m.triangles.push_back({{polygon[0], polygon[i], polygon[i + 1]}, material});
    } else if (key == "usemtl") {
      const auto it = materials.find(std::string(rest));
      current = -1;
      if (it != materials.end()) current = it->second;
      if (current < 0) {
        m.materials.push_back(neutral_material());
        current = materials[std::string(rest)] = int(m.materials.size()) - 1;
      }
    } else if (key == "mtllib") {
      // A name with spaces is more common in these libraries than several names on one line.
      std::optional<std::string> lib = read(join(folder, rest));
      if (lib) {
        parse_mtl(*lib, folder, read, m, materials);
        return;
      }
      for (std::string_view names = rest; !names.empty();) {
        const auto [name, next] = keyword(names);
        if (auto one = read(join(folder, name))) parse_mtl(*one, folder, read, m, materials);
        names = next;
      }
    }
  });
  return m;
}

}  // namespace camdepth::render
