#include "data/render/zip.h"

#include <zip.h>

#include <stdexcept>

namespace camdepth::render {

struct ZipArchive::Handle {
  zip_t* archive = nullptr;
};

ZipArchive::ZipArchive(const std::string& path) : path_(path), handle_(std::make_unique<Handle>()) {
  int error = 0;
  handle_->archive = zip_open(path.c_str(), ZIP_RDONLY, &error);
  if (!handle_->archive) {
    zip_error_t e;
    zip_error_init_with_code(&e, error);
    const std::string why = zip_error_strerror(&e);
    zip_error_fini(&e);
    throw std::runtime_error(path + ": cannot open as a zip archive: " + why);
  }
}

ZipArchive::~ZipArchive() { zip_discard(handle_->archive); }

std::optional<std::string> ZipArchive::read(const std::string& member) const {
  const std::string name = !member.empty() && member[0] == '/' ? member.substr(1) : member;
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat(handle_->archive, name.c_str(), 0, &st) != 0) return std::nullopt;
  if (!(st.valid & ZIP_STAT_SIZE)) throw std::runtime_error(path_ + ": " + name + ": no size");
  zip_file_t* file = zip_fopen(handle_->archive, name.c_str(), 0);
  if (!file) throw std::runtime_error(path_ + ": " + name + ": " + zip_strerror(handle_->archive));
  std::string bytes(size_t(st.size), '\0');
  const zip_int64_t got = zip_fread(file, bytes.data(), st.size);
  zip_fclose(file);
  if (got < 0 || zip_uint64_t(got) != st.size)
    throw std::runtime_error(path_ + ": " + name + ": truncated or corrupt member");
  return bytes;
}

std::vector<std::string> ZipArchive::members() const {
  std::vector<std::string> names;
  const zip_int64_t n = zip_get_num_entries(handle_->archive, 0);
  for (zip_int64_t i = 0; i < n; ++i)
    if (const char* name = zip_get_name(handle_->archive, zip_uint64_t(i), 0))
      names.push_back(name);
  return names;
}

}  // namespace camdepth::render
