// POST /v2/models/camdepth/infer (the Open Inference Protocol): a JSON header and binary tensors
// straight into the daemon's reader and decoder: images and intrinsics, or a 4xx HttpError,
// never more.
#include "server/infer_request.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  camdepth::fuzz::limit_decoded_pixels();
  return 0;
}

// The first line of the input is the Inference-Header-Content-Length header ("" for none), the
// rest the body.
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace camdepth;
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t eol = input.find('\n');
  server::HttpRequest r;
  r.method = "POST";
  r.path = "/v2/models/camdepth/infer";
  if (eol != std::string::npos && eol > 0)
    r.headers["inference-header-content-length"] = input.substr(0, eol);
  const std::string body = eol == std::string::npos ? input : input.substr(eol + 1);
  r.body = body;
  Limits limits;
  limits.max_pixels = fuzz::kMaxPixels;
  try {
    const server::InferRequest req = server::read_infer_request(r, 4);
    const std::vector<cv::Mat> images = server::decode_infer_images(req, limits);
    if (images.size() != req.count() || req.count() == 0)
      fuzz::unexpected(std::to_string(images.size()) + " images for " +
                       std::to_string(req.count()) + " intrinsics");
    for (const cv::Mat& m : images)
      if (m.type() != CV_8UC3 || m.size() != images.front().size())
        fuzz::unexpected("an image of another type or size");
  } catch (const server::HttpError& e) {
    if (e.status < 400 || e.status > 499)
      fuzz::unexpected("status " + std::to_string(e.status) + ": " + e.what());
  }
  return 0;
}
