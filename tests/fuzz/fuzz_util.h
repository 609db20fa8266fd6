#pragma once
// Shared by the fuzz targets: a failure that is not a clean refusal aborts, which libFuzzer
// reports as a crash and saves the input that caused it.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace camdepth::fuzz {

// The image limit of every fuzzer that decodes (the daemon's max_pixels, kept small so that no
// input makes the fuzzer run out of memory); OpenCV is held to it too, as camdepthd holds it.
constexpr long long kMaxPixels = 4'000'000;

inline void limit_decoded_pixels() {
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  setenv("OPENCV_IO_MAX_IMAGE_PIXELS", std::to_string(kMaxPixels).c_str(), 1);
}

[[noreturn]] inline void unexpected(const std::string& what) {
  std::fprintf(stderr, "fuzz: not a clean refusal: %s\n", what.c_str());
  std::abort();
}

// For readers that take a path: the input as a file of this process (overwritten each run).
inline std::string as_file(const uint8_t* data, size_t size, const std::string& suffix) {
  const char* dir = std::getenv("TMPDIR");
  const std::string path = std::string(dir && *dir ? dir : "/tmp") + "/camdepth-fuzz-" +
                           std::to_string(::getpid()) + suffix;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) unexpected("cannot write " + path);
  return path;
}

}  // namespace camdepth::fuzz
