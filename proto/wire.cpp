#include "proto/wire.h"

#include <array>
#include <cctype>

namespace camdepth::proto {
namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::array<int8_t, 256> decoding_table() {
  std::array<int8_t, 256> t;
  t.fill(-1);
  for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(kAlphabet[i])] = static_cast<int8_t>(i);
  for (const char c : {' ', '\t', '\n', '\r', '\f', '\v'}) t[static_cast<unsigned char>(c)] = -2;
  t['='] = -3;
  return t;
}

size_t base64_size(size_t bytes) { return (bytes + 2) / 3 * 4; }

// Appends the base64 of bytes to out, sized once and written by index: maps are megabytes.
void append_base64(std::string& out, const std::string& bytes) {
  const size_t start = out.size();
  out.resize(start + base64_size(bytes.size()), '=');
  const auto* in = reinterpret_cast<const uint8_t*>(bytes.data());
  char* o = out.data() + start;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3, o += 4) {
    const uint32_t v = (uint32_t(in[i]) << 16) | (uint32_t(in[i + 1]) << 8) | in[i + 2];
    o[0] = kAlphabet[v >> 18];
    o[1] = kAlphabet[(v >> 12) & 63];
    o[2] = kAlphabet[(v >> 6) & 63];
    o[3] = kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const uint32_t v = (uint32_t(in[i]) << 16) | (two ? uint32_t(in[i + 1]) << 8 : 0);
    o[0] = kAlphabet[v >> 18];
    o[1] = kAlphabet[(v >> 12) & 63];
    if (two) o[2] = kAlphabet[(v >> 6) & 63];
  }
}

// meta's compact text without its closing brace, ready for the "data" member.
std::string open_object(const nlohmann::json& meta) {
  std::string text = meta.dump();
  text.pop_back();
  if (text.size() > 1) text += ",";
  return text + "\"data\":\"";
}

}  // namespace

std::string base64_encode(const std::string& bytes) {
  std::string out;
  append_base64(out, bytes);
  return out;
}

std::optional<std::string> base64_decode(const std::string& text) {
  // -1: not base64; -2: whitespace (skipped); -3: padding.
  static const std::array<int8_t, 256> table = decoding_table();
  std::string out(text.size() / 4 * 3 + 3, '\0');
  char* o = out.data();
  uint32_t acc = 0;
  int bits = 0;
  size_t padding = 0;
  for (const char c : text) {
    const int8_t v = table[static_cast<unsigned char>(c)];
    if (v >= 0) {
      if (padding > 0) return std::nullopt;  // data after padding
      acc = (acc << 6) | static_cast<uint32_t>(v);
      bits += 6;
      if (bits >= 8) {
        bits -= 8;
        *o++ = static_cast<char>((acc >> bits) & 0xFF);
      }
    } else if (v == -3) {
      ++padding;
    } else if (v == -1) {
      return std::nullopt;
    }
  }
  if (padding > 2 || bits >= 6) return std::nullopt;  // a lone 6-bit symbol cannot end the data
  out.resize(static_cast<size_t>(o - out.data()));
  return out;
}

nlohmann::json intrinsics_json(const Intrinsics& k) {
  return {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}};
}

void append_object_with_data(std::string& out, const nlohmann::json& meta,
                             const std::string& bytes) {
  out += open_object(meta);
  append_base64(out, bytes);
  out += "\"}";
}

size_t object_with_data_size(const nlohmann::json& meta, size_t bytes) {
  return open_object(meta).size() + base64_size(bytes) + 2;
}

std::vector<std::string> lift_data_members(std::string& text) {
  // Inside a JSON string every quote is escaped, so an unescaped "data" followed by a colon
  // can only be a member name.
  std::vector<std::string> values;
  std::string out;
  out.reserve(text.size() / 8);
  size_t copied = 0, at = 0;
  while ((at = text.find("\"data\"", at)) != std::string::npos) {
    size_t v = at + 6;
    while (v < text.size() && std::isspace(static_cast<unsigned char>(text[v]))) ++v;
    if (v >= text.size() || text[v] != ':') {
      at += 6;
      continue;
    }
    ++v;
    while (v < text.size() && std::isspace(static_cast<unsigned char>(text[v]))) ++v;
    const size_t end =
        v < text.size() && text[v] == '"' ? text.find('"', v + 1) : std::string::npos;
    if (end == std::string::npos || text.find('\\', v) < end) {
      at = v;
      continue;
    }
    out.append(text, copied, v - copied);
    out += "\"#" + std::to_string(values.size()) + "\"";
    values.emplace_back(text, v + 1, end - v - 1);
    copied = at = end + 1;
  }
  out.append(text, copied, std::string::npos);
  text = std::move(out);
  return values;
}

std::string problem_type(const std::string& slug) { return "urn:camdepth:problem:" + slug; }

}  // namespace camdepth::proto
