#include "data/render/catalog.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include "data/render/obj.h"
#include "data/render/zip.h"

namespace camdepth::render {
namespace {

void append_utf8(std::string& out, unsigned code) {
  if (code < 0x80) {
    out += char(code);
  } else if (code < 0x800) {
    out += char(0xC0 | (code >> 6));
    out += char(0x80 | (code & 0x3F));
  } else {
    out += char(0xE0 | (code >> 12));
    out += char(0x80 | ((code >> 6) & 0x3F));
    out += char(0x80 | (code & 0x3F));
  }
}

// One logical line's key or value with its escapes resolved; bytes are ISO-8859-1.
std::string unescape(const std::string& raw) {
  std::string out;
  for (size_t i = 0; i < raw.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(raw[i]);
    if (c != '\\' || i + 1 == raw.size()) {
      append_utf8(out, c);
      continue;
    }
    const char e = raw[++i];
    if (e == 'u' && i + 4 < raw.size()) {
      const std::string hex = raw.substr(i + 1, 4);
      char* end = nullptr;
      const unsigned long code = std::strtoul(hex.c_str(), &end, 16);
      if (hex.size() == 4 && end == hex.c_str() + 4) {
        append_utf8(out, unsigned(code));
        i += 4;
        continue;
      }
    }
    out += e == 't' ? '\t' : e == 'n' ? '\n' : e == 'r' ? '\r' : e == 'f' ? '\f' : e;
  }
  return out;
}

double number(const std::map<std::string, std::string>& p, const std::string& key,
              double fallback) {
  const auto it = p.find(key);
  if (it == p.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  return end == it->second.c_str() ? fallback : v;
}

std::string text(const std::map<std::string, std::string>& p, const std::string& key) {
  const auto it = p.find(key);
  return it == p.end() ? std::string() : it->second;
}

std::string folder_of(const std::string& member) {
  const size_t slash = member.rfind('/');
  return slash == std::string::npos ? std::string() : member.substr(0, slash);
}

// A catalogue's properties inside its archive.
std::map<std::string, std::string> read_catalogue(const ZipArchive& zip,
                                                  const std::string& member) {
  const std::optional<std::string> props = zip.read(member);
  if (!props) throw std::runtime_error(zip.path() + ": no " + member);
  return parse_properties(*props);
}

// What every catalogue entry "#N" names: its id, name, category and creator.
template <typename Entry>
void read_names(const std::map<std::string, std::string>& p, const std::string& k, Entry& e) {
  e.id = text(p, "id" + k);
  e.name = text(p, "name" + k);
  e.category = text(p, "category" + k);
  e.creator = text(p, "creator" + k);
}

// Entry numbers of a catalogue: the N of every "id#N".
std::vector<int> entries(const std::map<std::string, std::string>& p) {
  std::vector<int> numbers;
  for (const auto& [key, value] : p)
    if (key.rfind("id#", 0) == 0) numbers.push_back(std::atoi(key.c_str() + 3));
  std::sort(numbers.begin(), numbers.end());
  return numbers;
}

// The model in the catalogue's frame, scaled to its box in metres, bottom centre at 0.
void place_in_box(Mesh& m, const FurniturePiece& piece) {
  const auto& r = piece.rotation;
  auto rotate = [&](std::array<float, 3>& v) {
    const double x = v[0], y = v[1], z = v[2];
    v = {float(r[0] * x + r[1] * y + r[2] * z), float(r[3] * x + r[4] * y + r[5] * z),
         float(r[6] * x + r[7] * y + r[8] * z)};
  };
  for (auto& p : m.positions) rotate(p);
  for (auto& n : m.normals) rotate(n);
  std::array<float, 3> lo{1e30f, 1e30f, 1e30f}, hi{-1e30f, -1e30f, -1e30f};
  for (const auto& tri : m.triangles)
    for (const auto& c : tri.corners)
      for (size_t a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], m.positions[size_t(c.position)][a]);
        hi[a] = std::max(hi[a], m.positions[size_t(c.position)][a]);
      }
  const double size[3] = {piece.width, piece.height, piece.depth};
  double scale[3];
  for (size_t a = 0; a < 3; ++a) {
    const double extent = hi[a] - lo[a];
    scale[a] = extent > 1e-9 ? size[a] / extent : 1.0;
  }
  const double origin[3] = {0.5 * (lo[0] + hi[0]), lo[1], 0.5 * (lo[2] + hi[2])};
  for (auto& p : m.positions)
    for (size_t a = 0; a < 3; ++a) p[a] = float((p[a] - origin[a]) * scale[a]);
  // Normals transform with the inverse scale.
  for (auto& n : m.normals) {
    double v[3];
    for (size_t a = 0; a < 3; ++a) v[a] = n[a] / scale[a];
    const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (size_t a = 0; a < 3; ++a) n[a] = float(len > 0 ? v[a] / len : 0);
  }
}

}  // namespace

std::map<std::string, std::string> parse_properties(const std::string& text) {
  std::map<std::string, std::string> out;
  size_t i = 0;
  while (i < text.size()) {
    // A logical line: physical lines joined where one ends in an odd number of backslashes.
    std::string line;
    for (;;) {
      size_t end = text.find('\n', i);
      if (end == std::string::npos) end = text.size();
      std::string part = text.substr(i, end - i);
      i = end + 1;
      if (!part.empty() && part.back() == '\r') part.pop_back();
      size_t start = line.empty() ? 0 : part.find_first_not_of(" \t\f");
      if (start == std::string::npos) start = part.size();
      line += part.substr(start);
      size_t slashes = 0;
      while (slashes < line.size() && line[line.size() - 1 - slashes] == '\\') ++slashes;
      if (slashes % 2 == 0 || i >= text.size()) break;
      line.pop_back();
    }
    const size_t first = line.find_first_not_of(" \t\f");
    if (first == std::string::npos || line[first] == '#' || line[first] == '!') continue;
    size_t sep = first;
    while (sep < line.size() && line[sep] != '=' && line[sep] != ':' && line[sep] != ' ' &&
           line[sep] != '\t') {
      sep += line[sep] == '\\' ? 2 : 1;
    }
    sep = std::min(sep, line.size());
    const std::string key = unescape(line.substr(first, sep - first));
    size_t value = line.find_first_not_of(" \t\f", sep);
    if (value != std::string::npos && (line[value] == '=' || line[value] == ':'))
      value = line.find_first_not_of(" \t\f", value + 1);
    out[key] = value == std::string::npos ? std::string() : unescape(line.substr(value));
  }
  return out;
}

struct FurnitureCatalog::Cache {
  std::mutex mutex;
  std::map<size_t, std::shared_ptr<const Mesh>> meshes;
  std::map<size_t, std::string> failures;  // read once: a broken model stays broken
};

std::shared_ptr<const FurnitureCatalog> FurnitureCatalog::load(const std::string& folder) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(folder))
    throw std::runtime_error(folder + ": no such folder of furniture libraries");
  std::vector<std::string> libraries;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.path().extension() == ".sh3f") libraries.push_back(e.path().string());
  std::sort(libraries.begin(), libraries.end());
  auto catalog = std::make_shared<FurnitureCatalog>();
  catalog->cache_ = std::make_shared<Cache>();
  for (const std::string& path : libraries) {
    const ZipArchive zip(path);
    const auto p = read_catalogue(zip, "PluginFurnitureCatalog.properties");
    for (int n : entries(p)) {
      const std::string k = "#" + std::to_string(n);
      FurniturePiece f;
      read_names(p, k, f);
      f.library = fs::path(path).filename().string();
      f.licence = text(p, "license");
      f.archive = path;
      f.model = text(p, "model" + k);
      f.width = number(p, "width" + k, 0) / 100;
      f.depth = number(p, "depth" + k, 0) / 100;
      f.height = number(p, "height" + k, 0) / 100;
      f.elevation = number(p, "elevation" + k, 0) / 100;
      const double top = number(p, "dropOnTopElevation" + k, -1);
      f.drop_on_top = top < 0 ? -1 : top / 100;
      f.door_or_window = text(p, "doorOrWindow" + k) == "true";
      const std::string rotation = text(p, "modelRotation" + k);
      if (!rotation.empty()) {
        const char* s = rotation.c_str();
        for (double& v : f.rotation) {
          char* end = nullptr;
          v = std::strtod(s, &end);
          if (end == s) throw std::runtime_error(path + ": bad modelRotation" + k);
          s = end;
        }
      }
      // A piece without a model or a size cannot be placed; the rest of the library can.
      if (f.model.empty() || f.width <= 0 || f.depth <= 0 || f.height <= 0) continue;
      catalog->pieces_.push_back(std::move(f));
    }
  }
  return catalog;
}

std::shared_ptr<const FurnitureCatalog> FurnitureCatalog::installed() {
  static const std::shared_ptr<const FurnitureCatalog> catalog = [] {
    const char* env = std::getenv("CAMDEPTH_FURNITURE_DIR");
    const std::string folder = env && *env ? env : "/usr/share/sweethome3d/furniture";
    return std::filesystem::is_directory(folder) ? load(folder) : nullptr;
  }();
  return catalog;
}

std::shared_ptr<const Mesh> FurnitureCatalog::mesh(size_t index) const {
  if (index >= pieces_.size())
    throw std::out_of_range("no furniture piece " + std::to_string(index));
  {
    std::lock_guard<std::mutex> lock(cache_->mutex);
    const auto it = cache_->meshes.find(index);
    if (it != cache_->meshes.end()) return it->second;
    const auto failed = cache_->failures.find(index);
    if (failed != cache_->failures.end()) throw std::runtime_error(failed->second);
  }
  try {
    auto shared = std::make_shared<const Mesh>(read_mesh(pieces_[index]));
    std::lock_guard<std::mutex> lock(cache_->mutex);
    return cache_->meshes.emplace(index, shared).first->second;
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(cache_->mutex);
    cache_->failures.emplace(index, e.what());
    throw;
  }
}

Mesh FurnitureCatalog::read_mesh(const FurniturePiece& piece) {
  const ZipArchive zip(piece.archive);
  const std::optional<std::string> obj = zip.read(piece.model);
  if (!obj) throw std::runtime_error(piece.archive + ": no model " + piece.model);
  std::string folder = folder_of(piece.model);
  if (!folder.empty() && folder[0] == '/') folder.erase(0, 1);
  Mesh m = parse_obj(*obj, folder, [&](const std::string& member) { return zip.read(member); });
  m.triangles.erase(std::remove_if(m.triangles.begin(), m.triangles.end(),
                                   [&](const Mesh::Triangle& t) {
                                     return m.materials[size_t(t.material)].opacity < 0.5;
                                   }),
                    m.triangles.end());
  if (m.triangles.empty())
    throw std::runtime_error(piece.archive + ": " + piece.model + " has no opaque surface");
  place_in_box(m, piece);
  m.build();
  return m;
}

std::vector<SurfaceTexture> load_textures(const std::string& archive,
                                          const std::string& properties) {
  const ZipArchive zip(archive);
  const auto p = read_catalogue(zip, properties);
  std::vector<SurfaceTexture> out;
  for (int n : entries(p)) {
    const std::string k = "#" + std::to_string(n);
    SurfaceTexture t;
    read_names(p, k, t);
    t.width = number(p, "width" + k, 0) / 100;
    t.height = number(p, "height" + k, 0) / 100;
    const std::string image = text(p, "image" + k);
    const std::optional<std::string> bytes = zip.read(image);
    if (!bytes) throw std::runtime_error(archive + ": texture " + t.id + " has no image " + image);
    t.image = decode_texture(*bytes);
    if (!t.image || t.width <= 0 || t.height <= 0)
      throw std::runtime_error(archive + ": texture " + t.id + " is not a sized image");
    out.push_back(std::move(t));
  }
  return out;
}

const std::vector<SurfaceTexture>& installed_textures() {
  static const std::vector<SurfaceTexture> textures = [] {
    const char* env = std::getenv("CAMDEPTH_SWEETHOME3D_JAR");
    const std::string jar =
        env && *env ? env : "/usr/local/share/camdepth/sweethome3d/sweethome3d.jar";
    if (!std::filesystem::exists(jar)) return std::vector<SurfaceTexture>{};
    return load_textures(jar, "com/eteks/sweethome3d/io/DefaultTexturesCatalog.properties");
  }();
  return textures;
}

}  // namespace camdepth::render
