#pragma once
// Sweet Home 3D's catalogues: furniture libraries (.sh3f: a zip of OBJ models and a
// PluginFurnitureCatalog.properties listing each piece's category and real size) and texture
// catalogues (photographic floor and wall images with their size on the surface).
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "data/render/mesh.h"

namespace camdepth::render {

// Java .properties text (ISO-8859-1, '\' escapes and continuations), values as UTF-8.
std::map<std::string, std::string> parse_properties(const std::string& text);

struct FurniturePiece {
  std::string id, name, category, creator;
  std::string library, licence;             // the .sh3f's name and its licence line
  std::string archive, model;               // the .sh3f's path and the OBJ member in it
  double width = 0, depth = 0, height = 0;  // metres: x, z, y of the placed model
  double elevation = 0;                     // metres above the floor it is mounted at
  double drop_on_top = -1;                  // height things stand on; < 0: its height
  bool door_or_window = false;
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major, model to catalogue
};

class FurnitureCatalog {
 public:
  // Every *.sh3f in `folder`. Throws std::runtime_error naming a library that cannot be read.
  static std::shared_ptr<const FurnitureCatalog> load(const std::string& folder);
  // The libraries of Debian's sweethome3d-furniture (or $CAMDEPTH_FURNITURE_DIR), read once;
  // null when they are not installed.
  static std::shared_ptr<const FurnitureCatalog> installed();

  const std::vector<FurniturePiece>& pieces() const { return pieces_; }
  // The piece as it stands in a room: its model rotated, scaled to the catalogue's width,
  // height and depth in metres, the bottom centre at the origin, the front towards +z, glass
  // left out, the hierarchy built. Read on first use and kept; safe from any thread. Throws
  // std::runtime_error when the model is missing or malformed.
  std::shared_ptr<const Mesh> mesh(size_t piece) const;

 private:
  struct Cache;
  // Parsed outside the cache's lock: a large model takes a while and others may be wanted.
  static Mesh read_mesh(const FurniturePiece& piece);
  std::vector<FurniturePiece> pieces_;
  std::shared_ptr<Cache> cache_;
};

struct SurfaceTexture {
  std::string id, name, category, creator;
  double width = 0, height = 0;  // metres one copy of the image covers
  std::shared_ptr<const cv::Mat> image;
};

// The texture catalogue `properties` inside the zip (or jar) at `archive`, images decoded.
std::vector<SurfaceTexture> load_textures(const std::string& archive,
                                          const std::string& properties);
// Sweet Home 3D's own textures (floors, tiles, bricks, stone, wood) from its jar, where
// tools/install-deps.sh puts it (or $CAMDEPTH_SWEETHOME3D_JAR); empty when it is absent.
const std::vector<SurfaceTexture>& installed_textures();

}  // namespace camdepth::render
