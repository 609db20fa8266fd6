#pragma once
// POST /v2/models/camdepth/infer (the Open Inference Protocol, server/open_inference.cpp) read
// into images, intrinsics and the outputs asked for: a JSON header whose tensors come as JSON
// "data" or, with the binary tensor data extension, as bytes after it. Every refusal is an
// HttpError (400 malformed, 413 over the limits, 422 intrinsics that do not fit the image).
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "engine/camera.h"
#include "server/http.h"

namespace camdepth::server {

struct InferTensor {
  std::string name, datatype;
  std::vector<int64_t> shape;
  const nlohmann::json* data = nullptr;  // its JSON elements, or
  std::string_view bytes;                // its binary ones
  bool binary = false;
};

struct InferOutput {
  std::string name;  // inverse_depth, confidence or normals
  bool binary = false;
};

// A request read but not decoded: the images are decoded once the request has its place among
// the requests in flight. Views into the request's body, which must outlive it.
struct InferRequest {
  std::unique_ptr<const nlohmann::json> header;  // what the tensors' data point into
  InferTensor image;
  std::vector<Intrinsics> intrinsics;  // one per image
  std::vector<InferOutput> outputs;
  size_t count() const { return intrinsics.size(); }
};

// The header, its tensors and the outputs asked for; at most max_batch images.
InferRequest read_infer_request(const HttpRequest& r, int max_batch);
// The images as RGB, checked against the limits and their intrinsics.
std::vector<cv::Mat> decode_infer_images(const InferRequest& req, const Limits& limits);

}  // namespace camdepth::server
