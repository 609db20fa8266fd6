#pragma once
// FNV-1a, 64 bits: a fast checksum of bytes, not a cryptographic one. It keys and checks the
// kernel cache (engine/device.cpp) and fingerprints rendered images in the tests.
#include <cstdint>
#include <string_view>

namespace camdepth {

constexpr uint64_t kFnv1aBasis = 1469598103934665603ull;

// Continues h over bytes: fnv1a(b, fnv1a(a)) == fnv1a(a + b).
inline uint64_t fnv1a(std::string_view bytes, uint64_t h = kFnv1aBasis) {
  for (const unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}

}  // namespace camdepth
