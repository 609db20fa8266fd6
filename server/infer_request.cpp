#include "server/infer_request.h"

#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "engine/error.h"
#include "io/image_header.h"
#include "io/images.h"
#include "proto/wire.h"
#include "server/predict_request.h"

namespace camdepth::server {
namespace {

using nlohmann::json;

constexpr const char* kHeaderLength = "inference-header-content-length";

HttpError bad_request(const std::string& detail) {
  return HttpError(400, "malformed-request", "Bad Request", detail);
}

using Tensor = InferTensor;

// Each dimension is at most 2^24 (shape_of) and the product is kept below 2^40: no overflow.
int64_t element_count(const Tensor& t) {
  int64_t n = 1;
  for (const int64_t d : t.shape) {
    n *= d;
    if (n > (int64_t{1} << 40)) throw bad_request("input '" + t.name + "' is far too large");
  }
  return n;
}

// JSON data may be nested in the tensor's shape or flat; both are its row-major elements.
void flatten(const json& data, std::vector<const json*>& out) {
  if (!data.is_array()) {
    out.push_back(&data);
    return;
  }
  for (const json& d : data) flatten(d, out);
}

std::vector<const json*> json_elements(const Tensor& t) {
  std::vector<const json*> elements;
  flatten(*t.data, elements);
  if (static_cast<int64_t>(elements.size()) != element_count(t))
    throw bad_request("input '" + t.name + "' has " + std::to_string(elements.size()) +
                      " elements for shape " + json(t.shape).dump());
  return elements;
}

std::vector<int64_t> shape_of(const json& input, const std::string& name) {
  if (!input.contains("shape") || !input["shape"].is_array())
    throw bad_request("input '" + name + "' has no shape");
  std::vector<int64_t> shape;
  for (const json& d : input["shape"]) {
    if (!d.is_number_integer() || d.get<int64_t>() < 1 || d.get<int64_t>() > (1 << 24))
      throw bad_request("input '" + name + "' has a bad shape " + input["shape"].dump());
    shape.push_back(d.get<int64_t>());
  }
  return shape;
}

// The inputs of the JSON header, each with its data or its slice of the binary part.
std::map<std::string, Tensor> read_inputs(const json& header, std::string_view binary) {
  if (!header.contains("inputs") || !header["inputs"].is_array())
    throw bad_request("the request has no \"inputs\" array");
  std::map<std::string, Tensor> inputs;
  size_t offset = 0;
  for (const json& in : header["inputs"]) {
    if (!in.is_object() || !in.contains("name") || !in["name"].is_string() ||
        !in.contains("datatype") || !in["datatype"].is_string())
      throw bad_request("each input needs a name and a datatype");
    Tensor t;
    t.name = in["name"];
    t.datatype = in["datatype"];
    t.shape = shape_of(in, t.name);
    const json* size = in.contains("parameters") && in["parameters"].is_object() &&
                               in["parameters"].contains("binary_data_size")
                           ? &in["parameters"]["binary_data_size"]
                           : nullptr;
    if (size) {
      if (!size->is_number_unsigned() || size->get<uint64_t>() > binary.size() - offset)
        throw bad_request("input '" + t.name + "': binary_data_size is not within the body");
      t.bytes = binary.substr(offset, size->get<size_t>());
      t.binary = true;
      offset += t.bytes.size();
    } else if (in.contains("data")) {
      t.data = &in["data"];
    } else {
      throw bad_request("input '" + t.name + "' has neither data nor binary_data_size");
    }
    if (!inputs.emplace(t.name, t).second) throw bad_request("input '" + t.name + "' is twice");
  }
  if (offset != binary.size())
    throw bad_request("the binary part has " + std::to_string(binary.size() - offset) +
                      " bytes that no input's binary_data_size claims");
  for (const auto& [name, t] : inputs)
    if (name != "image" && name != "intrinsics")
      throw bad_request("unknown input '" + name + "' (camdepth takes image and intrinsics)");
  for (const char* needed : {"image", "intrinsics"})
    if (!inputs.count(needed)) throw bad_request(std::string("input '") + needed + "' is missing");
  return inputs;
}

// image as UINT8 [N,H,W,3]: N RGB images.
std::vector<cv::Mat> images_from_pixels(const Tensor& t, const Limits& limits) {
  if (t.shape.size() != 4 || t.shape[3] != 3)
    throw bad_request("a UINT8 image is [N,H,W,3], not " + json(t.shape).dump());
  const int n = static_cast<int>(t.shape[0]), h = static_cast<int>(t.shape[1]),
            w = static_cast<int>(t.shape[2]);
  check_image_size(w, h, limits);
  const size_t per_image = size_t(h) * w * 3;
  std::vector<cv::Mat> images;
  if (t.binary) {
    if (t.bytes.size() != per_image * n)
      throw bad_request("image has " + std::to_string(t.bytes.size()) + " bytes for shape " +
                        json(t.shape).dump());
    for (int i = 0; i < n; ++i) {
      cv::Mat m(h, w, CV_8UC3);
      std::memcpy(m.data, t.bytes.data() + i * per_image, per_image);
      images.push_back(m);
    }
    return images;
  }
  const std::vector<const json*> elements = json_elements(t);
  for (int i = 0; i < n; ++i) {
    cv::Mat m(h, w, CV_8UC3);
    for (size_t j = 0; j < per_image; ++j) {
      const json& v = *elements[i * per_image + j];
      if (!v.is_number_unsigned() || v.get<uint64_t>() > 255)
        throw bad_request("image holds " + v.dump() + ", not a UINT8");
      m.data[j] = static_cast<uint8_t>(v.get<uint64_t>());
    }
    images.push_back(m);
  }
  return images;
}

// The elements of a BYTES tensor: in binary, each is a 4-byte little-endian length and its
// bytes; in JSON, camdepth reads each string as base64 (an encoded image is not UTF-8 text).
std::vector<std::string> byte_elements(const Tensor& t) {
  std::vector<std::string> out;
  if (!t.binary) {
    for (const json* e : json_elements(t)) {
      if (!e->is_string()) throw bad_request("a BYTES element in JSON is a base64 string");
      std::optional<std::string> bytes = proto::base64_decode(e->get<std::string>());
      if (!bytes) throw bad_request("a BYTES element is not valid base64");
      out.push_back(std::move(*bytes));
    }
    return out;
  }
  for (size_t at = 0; at < t.bytes.size();) {
    if (t.bytes.size() - at < 4) throw bad_request("a BYTES element's length is cut short");
    uint32_t length = 0;
    for (int b = 3; b >= 0; --b) length = length << 8 | static_cast<uint8_t>(t.bytes[at + b]);
    at += 4;
    if (length > t.bytes.size() - at) throw bad_request("a BYTES element runs past the data");
    out.emplace_back(t.bytes.substr(at, length));
    at += length;
  }
  if (static_cast<int64_t>(out.size()) != element_count(t))
    throw bad_request("image has " + std::to_string(out.size()) + " elements for shape " +
                      json(t.shape).dump());
  return out;
}

// image as BYTES [N] (or [N,1]): N encoded images, all of one size (the outputs are tensors).
std::vector<cv::Mat> images_from_files(const Tensor& t, const Limits& limits) {
  if (t.shape.size() > 2 || (t.shape.size() == 2 && t.shape[1] != 1))
    throw bad_request("a BYTES image is [N] or [N,1], not " + json(t.shape).dump());
  std::vector<cv::Mat> images;
  for (const std::string& file : byte_elements(t)) {
    const cv::Size declared = io::declared_size(file);
    check_image_size(declared.width, declared.height, limits);
    try {
      images.push_back(io::decode_rgb(file, "image"));
    } catch (const Error& e) {
      throw HttpError(400, "undecodable-image", "Undecodable image", e.what());
    }
    check_image_size(images.back().cols, images.back().rows, limits);
    if (images.back().size() != images.front().size())
      throw bad_request(
          "the images of one request must have one size: their outputs are one "
          "tensor");
  }
  return images;
}

std::vector<Intrinsics> intrinsics_of(const Tensor& t) {
  if (t.datatype != "FP32") throw bad_request("intrinsics are FP32, not " + t.datatype);
  if (t.shape.size() != 2 || t.shape[1] != 4)
    throw bad_request("intrinsics are [N,4] (fx, fy, cx, cy), not " + json(t.shape).dump());
  std::vector<float> v(static_cast<size_t>(element_count(t)));
  if (t.binary) {
    if (t.bytes.size() != v.size() * 4)
      throw bad_request("intrinsics have " + std::to_string(t.bytes.size()) + " bytes for " +
                        json(t.shape).dump());
    std::memcpy(v.data(), t.bytes.data(), t.bytes.size());  // little-endian, as the host
  } else {
    const std::vector<const json*> elements = json_elements(t);
    for (size_t i = 0; i < v.size(); ++i) {
      if (!elements[i]->is_number()) throw bad_request("intrinsics hold " + elements[i]->dump());
      v[i] = elements[i]->get<float>();
    }
  }
  std::vector<Intrinsics> out;
  for (size_t i = 0; i < v.size(); i += 4) out.push_back({v[i], v[i + 1], v[i + 2], v[i + 3]});
  return out;
}

std::vector<InferOutput> requested_outputs(const json& header) {
  bool binary_default = false;
  if (header.contains("parameters") && header["parameters"].is_object() &&
      header["parameters"].contains("binary_data_output"))
    binary_default = header["parameters"]["binary_data_output"].get<bool>();
  std::vector<InferOutput> out;
  if (!header.contains("outputs")) {
    for (const char* name : {"inverse_depth", "confidence", "normals"})
      out.push_back({name, binary_default});
    return out;
  }
  if (!header["outputs"].is_array()) throw bad_request("\"outputs\" is an array");
  for (const json& o : header["outputs"]) {
    if (!o.is_object() || !o.contains("name") || !o["name"].is_string())
      throw bad_request("each output needs a name");
    const std::string name = o["name"];
    if (name != "inverse_depth" && name != "confidence" && name != "normals")
      throw bad_request("unknown output '" + name +
                        "' (camdepth gives inverse_depth, confidence and normals)");
    bool binary = binary_default;
    if (o.contains("parameters") && o["parameters"].is_object() &&
        o["parameters"].contains("binary_data"))
      binary = o["parameters"]["binary_data"].get<bool>();
    out.push_back({name, binary});
  }
  return out;
}

// The JSON header and the binary part of a request body.
std::pair<json, std::string_view> split_body(const HttpRequest& r) {
  std::string_view text = r.body, binary;
  const std::string length = r.header(kHeaderLength);
  if (!length.empty()) {
    char* end = nullptr;
    const unsigned long long n = std::strtoull(length.c_str(), &end, 10);
    if (*end != '\0' || n > r.body.size())
      throw bad_request("Inference-Header-Content-Length is not within the body");
    text = r.body.substr(0, n);
    binary = r.body.substr(n);
  }
  try {
    json header = json::parse(text);
    if (!header.is_object()) throw bad_request("the request is not a JSON object");
    return {std::move(header), binary};
  } catch (const json::exception& e) {
    throw bad_request(std::string("the request is not valid JSON: ") + e.what());
  }
}

// The header, then the inputs' shapes checked against max_batch before anything is read
// into memory of their size.
InferRequest read_request(const HttpRequest& r, int max_batch) {
  auto [header, binary] = split_body(r);
  InferRequest req;
  req.header = std::make_unique<const json>(std::move(header));
  const std::map<std::string, Tensor> inputs = read_inputs(*req.header, binary);
  req.outputs = requested_outputs(*req.header);
  req.image = inputs.at("image");
  if (req.image.datatype != "UINT8" && req.image.datatype != "BYTES")
    throw bad_request("image is UINT8 [N,H,W,3] or BYTES [N], not " + req.image.datatype);
  if (req.image.shape.empty()) throw bad_request("image has an empty shape");
  const int64_t n = req.image.shape.front();
  if (n > max_batch)
    throw bad_request("at most max_batch (" + std::to_string(max_batch) + ") images per request");
  const Tensor& k = inputs.at("intrinsics");
  if (k.shape.empty() || k.shape.front() != n)
    throw bad_request("image has " + std::to_string(n) + " images and intrinsics " +
                      (k.shape.empty() ? "none" : std::to_string(k.shape.front())) + " rows");
  req.intrinsics = intrinsics_of(k);
  return req;
}

}  // namespace

InferRequest read_infer_request(const HttpRequest& r, int max_batch) {
  try {
    return read_request(r, max_batch);
  } catch (const json::exception& e) {  // a member of another type: "binary_data": "yes"
    throw bad_request(std::string("the request does not follow the protocol: ") + e.what());
  }
}

std::vector<cv::Mat> decode_infer_images(const InferRequest& req, const Limits& limits) {
  std::vector<cv::Mat> images = req.image.datatype == "UINT8"
                                    ? images_from_pixels(req.image, limits)
                                    : images_from_files(req.image, limits);
  for (size_t i = 0; i < images.size(); ++i)
    check_intrinsics(req.intrinsics[i], images[i].cols, images[i].rows, limits);
  return images;
}

}  // namespace camdepth::server
