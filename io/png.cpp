#include "io/png.h"

#include <zlib.h>

#include "engine/error.h"

namespace camdepth::io {
namespace {

void put_u32(std::string& out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(char((v >> shift) & 0xff));
}

void put_chunk(std::string& out, const char* type, const std::string& data) {
  put_u32(out, uint32_t(data.size()));
  const size_t start = out.size();
  out.append(type, 4);
  out += data;
  const auto* p = reinterpret_cast<const Bytef*>(out.data() + start);
  put_u32(out, uint32_t(crc32(0, p, uInt(out.size() - start))));
}

// Rows as PNG wants them: a filter byte (0, none) and big-endian samples.
std::string scanlines(const cv::Mat& m) {
  const size_t row_samples = size_t(m.cols) * m.channels();
  std::string raw(size_t(m.rows) * (1 + 2 * row_samples), '\0');
  char* dst = raw.data();
  for (int y = 0; y < m.rows; ++y) {
    *dst++ = 0;
    const uint16_t* src = m.ptr<uint16_t>(y);
    for (size_t i = 0; i < row_samples; ++i) {
      *dst++ = char(src[i] >> 8);
      *dst++ = char(src[i] & 0xff);
    }
  }
  return raw;
}

std::string deflate_all(const std::string& raw, int level) {
  z_stream s{};
  if (deflateInit(&s, level) != Z_OK) fail(ErrorKind::kIo, "cannot start zlib");
  std::string out(deflateBound(&s, uLong(raw.size())), '\0');
  s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data()));
  s.avail_in = uInt(raw.size());
  s.next_out = reinterpret_cast<Bytef*>(out.data());
  s.avail_out = uInt(out.size());
  const int rc = deflate(&s, Z_FINISH);
  out.resize(s.total_out);
  deflateEnd(&s);
  if (rc != Z_STREAM_END) fail(ErrorKind::kIo, "zlib could not compress the map");
  return out;
}

}  // namespace

std::string encode_png16(const cv::Mat& m, int level) {
  if (m.depth() != CV_16U || (m.channels() != 1 && m.channels() != 3) || m.empty())
    fail(ErrorKind::kInvalidArgument, "encode_png16 takes a non-empty CV_16UC1 or CV_16UC3 map");
  if (level < 0 || level > 9) fail(ErrorKind::kInvalidArgument, "PNG level must be 0-9");
  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string header;
  put_u32(header, uint32_t(m.cols));
  put_u32(header, uint32_t(m.rows));
  header += char(16);                         // bit depth
  header += char(m.channels() == 3 ? 2 : 0);  // colour type: RGB or grey
  header.append(3, '\0');                     // deflate, adaptive filtering, no interlace
  put_chunk(png, "IHDR", header);
  put_chunk(png, "IDAT", deflate_all(scanlines(m), level));
  put_chunk(png, "IEND", "");
  return png;
}

}  // namespace camdepth::io
