// The JSON encoding of POST /v1/predict (image as base64, intrinsics, outputs, format) and the
// Accept header, straight into the daemon's parser: a request or a 4xx HttpError, never more.
#include <cstdlib>

#include "tests/fuzz/fuzz_util.h"
#include "tests/fuzz/predict_input.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  camdepth::fuzz::limit_decoded_pixels();
  return 0;
}

// The first line of the input is the Accept header, the rest the body.
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace camdepth;
  const std::string input(reinterpret_cast<const char*>(data), size);
  const size_t eol = input.find('\n');
  server::HttpRequest r;
  r.method = "POST";
  r.path = "/v1/predict";
  r.headers["content-type"] = "application/json";
  if (eol != std::string::npos && eol > 0) r.headers["accept"] = input.substr(0, eol);
  const std::string body = eol == std::string::npos ? input : input.substr(eol + 1);
  r.body = body;
  try {
    fuzz::read_predict_input(r);
  } catch (const server::HttpError& e) {
    if (e.status < 400 || e.status > 499)
      fuzz::unexpected("status " + std::to_string(e.status) + ": " + e.what());
    // The problem body quotes parts of the request, which must not break its JSON.
    server::problem_response(e.status, e.slug, e.title, e.what(), "fuzz");
  }
  return 0;
}
