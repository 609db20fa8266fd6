#include "io/image_header.h"

#include <algorithm>
#include <cstdint>

namespace camdepth::io {
namespace {

uint32_t big_endian(const std::string& b, size_t at, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | static_cast<unsigned char>(b[at + i]);
  return v;
}

cv::Size png_size(const std::string& b) {
  // Signature, then the IHDR chunk: length, "IHDR", width, height.
  if (b.size() < 24 || b.compare(12, 4, "IHDR") != 0) return {};
  return {static_cast<int>(std::min<uint32_t>(big_endian(b, 16, 4), INT32_MAX)),
          static_cast<int>(std::min<uint32_t>(big_endian(b, 20, 4), INT32_MAX))};
}

cv::Size jpeg_size(const std::string& b) {
  // Walk the marker segments to the first start-of-frame (SOF0..SOF15 but DHT, JPG, DAC).
  size_t at = 2;
  while (at + 9 < b.size()) {
    if (static_cast<unsigned char>(b[at]) != 0xFF) return {};
    const unsigned marker = static_cast<unsigned char>(b[at + 1]);
    if (marker == 0xFF) {
      ++at;
      continue;
    }
    const uint32_t length = big_endian(b, at + 2, 2);
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC)
      return {static_cast<int>(big_endian(b, at + 7, 2)),
              static_cast<int>(big_endian(b, at + 5, 2))};
    at += 2 + length;
  }
  return {};
}

}  // namespace

cv::Size declared_size(const std::string& b) {
  if (b.size() >= 8 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) return png_size(b);
  if (b.size() >= 3 && b.compare(0, 3, "\xFF\xD8\xFF") == 0) return jpeg_size(b);
  return {};
}

}  // namespace camdepth::io
