#include "engine/safetensors.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/error.h"

namespace camdepth {
namespace {

using nlohmann::json;

constexpr uint64_t kMaxHeaderBytes = 100u << 20;  // the format's own limit

struct Extent {
  uint64_t begin, end;
  std::string name;
};

[[noreturn]] void bad_file(const std::string& path, const std::string& what) {
  fail(ErrorKind::kInvalidModel, path + ": " + what);
}

StoredTensor decode_tensor(const std::string& path, const std::string& name, const json& info,
                           const std::vector<char>& data, std::vector<Extent>& extents) {
  auto bad = [&](const std::string& what) { bad_file(path, "tensor '" + name + "': " + what); };
  if (!info.is_object() || !info.contains("dtype") || !info.contains("shape") ||
      !info.contains("data_offsets"))
    bad("needs dtype, shape and data_offsets");
  const json& dtype = info.at("dtype");
  if (!dtype.is_string()) bad("dtype is not a string");
  const std::string dt = dtype.get<std::string>();
  size_t elem = 0;
  if (dt == "F32") elem = 4;
  if (dt == "F16") elem = 2;
  if (elem == 0) bad("dtype " + dt + " is not supported (F32, F16)");
  StoredTensor t;
  uint64_t count = 1;
  if (!info.at("shape").is_array()) bad("shape is not a list");
  for (const json& d : info.at("shape")) {
    if (!d.is_number_unsigned() || d.get<uint64_t>() > (1u << 30)) bad("bad dimension in shape");
    t.shape.push_back(static_cast<int>(d.get<uint64_t>()));
    count *= d.get<uint64_t>();
    if (count > (uint64_t(1) << 32)) bad("too many elements");
  }
  const json& off = info.at("data_offsets");
  if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() ||
      !off[1].is_number_unsigned())
    bad("data_offsets must be two non-negative integers");
  const uint64_t begin = off[0].get<uint64_t>(), end = off[1].get<uint64_t>();
  if (begin > end || end > data.size())
    bad("data_offsets [" + std::to_string(begin) + ", " + std::to_string(end) +
        ") lie outside the data section of " + std::to_string(data.size()) + " bytes");
  if (end - begin != count * elem)
    bad("holds " + std::to_string(end - begin) + " bytes; its shape and dtype need " +
        std::to_string(count * elem));
  extents.push_back({begin, end, name});
  t.values.resize(count);
  const char* src = data.data() + begin;
  if (elem == 4) {
    std::memcpy(t.values.data(), src, count * 4);
  } else {
    for (uint64_t i = 0; i < count; ++i) {
      uint16_t h;
      std::memcpy(&h, src + 2 * i, 2);
      t.values[i] = half_to_float(h);
    }
  }
  for (float v : t.values)
    if (!std::isfinite(v)) bad("holds a NaN or infinite value");
  return t;
}

}  // namespace

float half_to_float(uint16_t h) {
  const uint32_t sign = (h & 0x8000u) << 16;
  uint32_t exp = (h >> 10) & 0x1f, mant = h & 0x3ffu, bits;
  if (exp == 0) {
    if (mant == 0) {
      bits = sign;
    } else {  // subnormal: normalize
      int e = -1;
      do {
        ++e;
        mant <<= 1;
      } while ((mant & 0x400u) == 0);
      bits = sign | uint32_t(127 - 15 - e) << 23 | (mant & 0x3ffu) << 13;
    }
  } else if (exp == 31) {
    bits = sign | 0x7f800000u | mant << 13;
  } else {
    bits = sign | (exp + 127 - 15) << 23 | mant << 13;
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

uint16_t float_to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint16_t sign = (x >> 16) & 0x8000u;
  const int exp = int((x >> 23) & 0xff) - 127 + 15;
  uint32_t mant = x & 0x7fffffu;
  if (((x >> 23) & 0xff) == 0xff) return sign | 0x7c00u | (mant ? 0x200u : 0);
  if (exp >= 31) return sign | 0x7c00u;
  if (exp <= 0) {
    if (exp < -10) return sign;
    mant |= 0x800000u;
    const int shift = 14 - exp;
    uint32_t half = mant >> shift;
    if ((mant >> (shift - 1)) & 1u) ++half;  // round half up
    return sign | uint16_t(half);
  }
  uint32_t half = uint32_t(exp) << 10 | mant >> 13;
  if (mant & 0x1000u) ++half;  // round to nearest (carry into the exponent is correct)
  return sign | uint16_t(half);
}

SafetensorsFile read_safetensors(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(ErrorKind::kIo, path + ": cannot open the model file");
  in.seekg(0, std::ios::end);
  const uint64_t size = static_cast<uint64_t>(in.tellg());
  in.seekg(0);
  if (size < 8) bad_file(path, "truncated: shorter than the 8-byte header length");
  unsigned char len_bytes[8];
  in.read(reinterpret_cast<char*>(len_bytes), 8);
  uint64_t header_len = 0;
  for (int i = 7; i >= 0; --i) header_len = header_len << 8 | len_bytes[i];
  if (header_len > kMaxHeaderBytes) bad_file(path, "header length is implausibly large");
  if (header_len > size - 8)
    bad_file(path, "header length " + std::to_string(header_len) + " runs past the end of the " +
                       std::to_string(size) + "-byte file");
  std::string header(header_len, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header_len));
  std::vector<char> data(size - 8 - header_len);
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  if (!in) fail(ErrorKind::kIo, path + ": read error");

  json j;
  try {
    j = json::parse(header);
  } catch (const json::exception& e) {
    bad_file(path, std::string("header is not valid JSON: ") + e.what());
  }
  if (!j.is_object()) bad_file(path, "header is not a JSON object");
  SafetensorsFile file;
  std::vector<Extent> extents;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() == "__metadata__") {
      if (!it->is_object()) bad_file(path, "__metadata__ is not an object");
      for (auto m = it->begin(); m != it->end(); ++m) {
        if (!m->is_string()) bad_file(path, "__metadata__ value '" + m.key() + "' is not a string");
        file.metadata[m.key()] = m->get<std::string>();
      }
      continue;
    }
    file.tensors[it.key()] = decode_tensor(path, it.key(), *it, data, extents);
  }
  std::sort(extents.begin(), extents.end(),
            [](const Extent& a, const Extent& b) { return a.begin < b.begin; });
  for (size_t i = 1; i < extents.size(); ++i)
    if (extents[i].begin < extents[i - 1].end)
      bad_file(path, "tensors '" + extents[i - 1].name + "' and '" + extents[i].name +
                         "' overlap in the data section");
  return file;
}

void write_safetensors(const std::string& path, const SafetensorsFile& file, bool as_f16) {
  json header = json::object();
  if (!file.metadata.empty()) header["__metadata__"] = file.metadata;
  uint64_t offset = 0;
  const size_t elem = as_f16 ? 2 : 4;
  for (const auto& [name, t] : file.tensors) {
    const uint64_t bytes = t.values.size() * elem;
    header[name] = {{"dtype", as_f16 ? "F16" : "F32"},
                    {"shape", t.shape},
                    {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');  // keeps the data 8-byte aligned
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) fail(ErrorKind::kIo, path + ": cannot open for writing");
  const uint64_t len = text.size();
  for (int i = 0; i < 8; ++i) out.put(static_cast<char>((len >> (8 * i)) & 0xff));
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  for (const auto& [name, t] : file.tensors) {
    if (as_f16) {
      for (float v : t.values) {
        const uint16_t h = float_to_half(v);
        out.write(reinterpret_cast<const char*>(&h), 2);
      }
    } else {
      out.write(reinterpret_cast<const char*>(t.values.data()),
                static_cast<std::streamsize>(t.values.size() * 4));
    }
  }
  if (!out) fail(ErrorKind::kIo, path + ": write failed");
}

}  // namespace camdepth
