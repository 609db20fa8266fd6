#pragma once
// The two encodings of POST /v1/predict (multipart/form-data and JSON) read into one request.
// Every way a request can be malformed is an HttpError with the status of proto/openapi.yaml.
#include <opencv2/core.hpp>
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

// 413 when the size a PNG or JPEG header declares is over the limits: checked before the
// request waits for a place, and before anything is allocated for the image.
void check_declared_size(const PredictRequest& req, const Limits& limits);

// 413 for an image over max_pixels or max_side.
void check_image_size(int width, int height, const Limits& limits);
// 422 for intrinsics that do not fit an image of that size (f <= 0, the principal point far
// outside).
void check_intrinsics(const Intrinsics& k, int width, int height, const Limits& limits);

// The image as 8-bit RGB: 400 for bytes that are no image, 413 over the limits, 422 for
// intrinsics that do not fit it (f <= 0, the principal point far outside).
cv::Mat decode_image(const PredictRequest& req, const Limits& limits);

}  // namespace camdepth::server
