#pragma once
// Wavefront OBJ meshes with their MTL materials and texture images, as Sweet Home 3D's
// furniture libraries store them.
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "data/render/mesh.h"

namespace camdepth::render {

// Bytes of a file named relative to the archive's root, or nothing when it is missing.
using FileReader = std::function<std::optional<std::string>(const std::string& path)>;

// Parses OBJ text whose material libraries and textures are named relative to `folder`.
// Polygons become triangle fans; materials missing from the libraries are a neutral grey and
// textures that cannot be read are dropped (the material keeps its colour). The mesh is not
// built. Throws std::runtime_error with the line number for malformed geometry.
Mesh parse_obj(const std::string& text, const std::string& folder, const FileReader& read);

// Parses MTL text into `mesh.materials`, mapping names to indices in `index`.
void parse_mtl(const std::string& text, const std::string& folder, const FileReader& read,
               Mesh& mesh, std::map<std::string, int>& index);

// An sRGB image decoded to 8-bit RGB, or null when the bytes are not an image.
std::shared_ptr<const cv::Mat> decode_texture(const std::string& bytes);

}  // namespace camdepth::render
