// Input images: the header check that refuses a declared size before decoding, then the
// decode to 8-bit RGB. Anything is an image within the limits or a kInvalidArgument error.
#include <opencv2/core.hpp>

#include "engine/error.h"
#include "io/images.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  camdepth::fuzz::limit_decoded_pixels();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace camdepth;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const cv::Size declared = io::declared_size(bytes);
  if (declared.width < 0 || declared.height < 0) fuzz::unexpected("a negative declared size");
  if (static_cast<long long>(declared.width) * declared.height > fuzz::kMaxPixels) return 0;
  try {
    const cv::Mat rgb = io::decode_rgb(bytes);
    if (rgb.type() != CV_8UC3 || rgb.empty()) fuzz::unexpected("decoded to something not RGB8");
    if (static_cast<long long>(rgb.cols) * rgb.rows > fuzz::kMaxPixels)
      fuzz::unexpected("decoded past the pixel limit");
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::kInvalidArgument)
      fuzz::unexpected(std::string("error of another kind: ") + e.what());
  }
  return 0;
}
