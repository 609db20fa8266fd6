#pragma once
// Read-only access to the members of a zip archive (Sweet Home 3D's .sh3f furniture libraries
// and its .jar), through libzip.
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace camdepth::render {

class ZipArchive {
 public:
  // Throws std::runtime_error naming the file when it is missing or not a zip archive.
  explicit ZipArchive(const std::string& path);
  ~ZipArchive();
  ZipArchive(const ZipArchive&) = delete;
  ZipArchive& operator=(const ZipArchive&) = delete;

  // A member's bytes, or nothing when the archive has no such member. A leading '/' is
  // ignored: catalogues name members as absolute paths. Throws when the member is corrupt.
  std::optional<std::string> read(const std::string& member) const;
  std::vector<std::string> members() const;
  const std::string& path() const { return path_; }

 private:
  struct Handle;
  std::string path_;
  std::unique_ptr<Handle> handle_;
};

}  // namespace camdepth::render
