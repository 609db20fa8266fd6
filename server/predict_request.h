#pragma once
// The two encodings of POST /v1/predict (multipart/form-data and JSON) read into one request.
// Every way a request can be malformed is an HttpError with the status of proto/openapi.yaml.
#include <optional>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "io/maps.h"
#include "server/http.h"

namespace camdepth::server {

struct PredictRequest {
  std::string image;  // encoded bytes, as sent
  Intrinsics k;
  std::vector<io::Output> outputs;
  io::MapFormat format = io::MapFormat::kExr;
  std::optional<std::string> raw_media_type;  // Accept asked for one file as the body
};

// 400 malformed, 406 an Accept this request cannot satisfy, 415 another content type,
// 422 intrinsics that are not finite numbers. Checks against the image (f > 0, principal
// point near the image) come after decoding.
PredictRequest parse_predict(const HttpRequest& r);

}  // namespace camdepth::server
