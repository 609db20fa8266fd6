#pragma once
// What camdepthd does with a POST /v1/predict before the engine sees it (server/service.cpp):
// parse the request, check the declared image size, decode and check the image and intrinsics.
#include "server/predict_request.h"
#include "tests/fuzz/fuzz_util.h"

namespace camdepth::fuzz {

inline void read_predict_input(const server::HttpRequest& r) {
  Limits limits;
  limits.max_pixels = kMaxPixels;
  const server::PredictRequest req = server::parse_predict(r);
  server::check_declared_size(req, limits);
  server::decode_image(req, limits);
}

}  // namespace camdepth::fuzz
