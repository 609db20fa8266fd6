#include "server/predict_request.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "engine/error.h"
#include "io/images.h"
#include "proto/wire.h"

namespace camdepth::server {
namespace {

using nlohmann::json;

[[noreturn]] void malformed(const std::string& detail) {
  throw HttpError(400, "malformed-request", "Bad Request", detail);
}

[[noreturn]] void bad_intrinsics(const std::string& detail) {
  throw HttpError(422, "invalid-intrinsics", "Invalid intrinsics", detail);
}

double finite(const std::string& name, double v) {
  if (!std::isfinite(v)) bad_intrinsics(name + " is not finite");
  return v;
}

double number_field(const std::string& name, std::string_view view) {
  const std::string text(view);
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == text.c_str() || *end != '\0')
    malformed("field " + name + " is not a number: '" + text.substr(0, 40) + "'");
  return finite(name, v);
}

// f, or fx and fy, then cx and cy, from a lookup that returns nullopt for a missing field.
template <class Get>
Intrinsics intrinsics_from(const Get& get) {
  Intrinsics k;
  const auto f = get("f"), fx = get("fx"), fy = get("fy"), cx = get("cx"), cy = get("cy");
  if (f && (fx || fy)) malformed("give f, or fx and fy, not both");
  if (f) {
    k.fx = k.fy = *f;
  } else if (fx && fy) {
    k.fx = *fx;
    k.fy = *fy;
  } else {
    malformed("the focal length is missing: give f, or fx and fy");
  }
  if (!cx || !cy) malformed("the principal point is missing: give cx and cy");
  k.cx = *cx;
  k.cy = *cy;
  return k;
}

std::vector<io::Output> outputs_from(const std::vector<std::string>& names) {
  std::vector<io::Output> outputs;
  for (const std::string& n : names) {
    const auto o = io::parse_output(n);
    if (!o) malformed("unknown output '" + n.substr(0, 40) + "'");
    if (std::find(outputs.begin(), outputs.end(), *o) == outputs.end()) outputs.push_back(*o);
  }
  if (outputs.empty()) malformed("outputs is empty");
  return outputs;
}

io::MapFormat format_from(const std::string& name) {
  const auto f = io::parse_format(name);
  if (!f) malformed("format must be exr or png, not '" + name.substr(0, 40) + "'");
  return *f;
}

PredictRequest from_multipart(const HttpRequest& r) {
  static const std::set<std::string> known = {"image", "f",  "fx",      "fy",
                                              "cx",    "cy", "outputs", "format"};
  for (const auto& [name, part] : r.parts)
    if (!known.count(name)) malformed("unknown form field '" + name.substr(0, 40) + "'");
  if (!r.duplicate_parts.empty())
    malformed("form field '" + r.duplicate_parts.begin()->first + "' is given twice");
  PredictRequest p;
  const auto image = r.parts.find("image");
  if (image == r.parts.end()) malformed("the image part is missing");
  p.image = image->second.content;
  p.k = intrinsics_from([&](const std::string& name) -> std::optional<double> {
    const auto it = r.parts.find(name);
    if (it == r.parts.end()) return std::nullopt;
    return number_field(name, it->second.content);
  });
  p.outputs = io::default_outputs();
  if (const auto it = r.parts.find("outputs"); it != r.parts.end()) {
    std::vector<std::string> names;
    std::stringstream s{std::string(it->second.content)};
    for (std::string n; std::getline(s, n, ',');) names.push_back(n);
    p.outputs = outputs_from(names);
  }
  if (const auto it = r.parts.find("format"); it != r.parts.end())
    p.format = format_from(std::string(it->second.content));
  return p;
}

double json_number(const json& j, const std::string& name) {
  if (!j.is_number()) malformed("intrinsics." + name + " must be a number");
  return finite(name, j.get<double>());
}

PredictRequest from_json(const HttpRequest& r) {
  json j;
  try {
    j = json::parse(r.body.begin(), r.body.end());
  } catch (const json::exception& e) {
    malformed(std::string("the body is not valid JSON: ") + e.what());
  }
  if (!j.is_object()) malformed("the body must be a JSON object");
  for (const auto& [key, value] : j.items())
    if (key != "image" && key != "intrinsics" && key != "outputs" && key != "format")
      malformed("unknown member '" + key.substr(0, 40) + "'");
  PredictRequest p;
  if (!j.contains("image") || !j["image"].is_string()) malformed("image must be a base64 string");
  const auto bytes = proto::base64_decode(j["image"].get_ref<const std::string&>());
  if (!bytes) malformed("image is not valid base64");
  p.image = *bytes;
  if (!j.contains("intrinsics") || !j["intrinsics"].is_object())
    malformed("intrinsics must be an object with f (or fx and fy), cx and cy");
  const json& k = j["intrinsics"];
  for (const auto& [key, value] : k.items())
    if (key != "f" && key != "fx" && key != "fy" && key != "cx" && key != "cy")
      malformed("unknown intrinsics member '" + key.substr(0, 40) + "'");
  p.k = intrinsics_from([&](const std::string& name) -> std::optional<double> {
    if (!k.contains(name)) return std::nullopt;
    return json_number(k[name], name);
  });
  p.outputs = io::default_outputs();
  if (j.contains("outputs")) {
    if (!j["outputs"].is_array()) malformed("outputs must be an array of names");
    std::vector<std::string> names;
    for (const json& n : j["outputs"]) {
      if (!n.is_string()) malformed("outputs must be an array of names");
      names.push_back(n.get<std::string>());
    }
    p.outputs = outputs_from(names);
  }
  if (j.contains("format")) {
    if (!j["format"].is_string()) malformed("format must be a string");
    p.format = format_from(j["format"].get<std::string>());
  }
  return p;
}

std::string media_type_of(const std::string& content_type) {
  std::string t = content_type.substr(0, content_type.find(';'));
  t.erase(std::remove_if(t.begin(), t.end(), ::isspace), t.end());
  std::transform(t.begin(), t.end(), t.begin(), ::tolower);
  return t;
}

// Accept naming exactly one of the file media types (and not JSON) asks for that file as the
// body; it then needs exactly one output of that type.
void apply_accept(const HttpRequest& r, PredictRequest& p) {
  const std::string accept = r.header("accept");
  std::set<std::string> wanted;
  std::stringstream s(accept);
  for (std::string item; std::getline(s, item, ',');) wanted.insert(media_type_of(item));
  if (wanted.count("application/json") || wanted.count("*/*") || accept.empty()) return;
  std::vector<std::string> files;
  for (const char* t : {"image/x-exr", "image/png", "application/vnd.ply"})
    if (wanted.count(t)) files.push_back(t);
  if (files.empty()) {
    throw HttpError(406, "not-acceptable", "Not Acceptable",
                    "responses are application/json, image/x-exr, image/png or "
                    "application/vnd.ply, not " +
                        accept.substr(0, 80));
  }
  if (files.size() != 1 || p.outputs.size() != 1)
    throw HttpError(406, "not-acceptable", "Not Acceptable",
                    "a file as the body needs exactly one output and one media type in Accept");
  const io::Output o = p.outputs.front();
  const bool is_map = o != io::Output::kPoints && o != io::Output::kPreview;
  if (files[0] == "image/x-exr" && is_map) p.format = io::MapFormat::kExr;
  if (files[0] == "image/png" && is_map) p.format = io::MapFormat::kPng;
  const char* produced = o == io::Output::kPoints          ? "application/vnd.ply"
                         : o == io::Output::kPreview       ? "image/png"
                         : p.format == io::MapFormat::kExr ? "image/x-exr"
                                                           : "image/png";
  if (files[0] != produced)
    throw HttpError(406, "not-acceptable", "Not Acceptable",
                    std::string(io::info(o).name) + " cannot be sent as " + files[0]);
  p.raw_media_type = files[0];
}

}  // namespace

PredictRequest parse_predict(const HttpRequest& r) {
  const std::string type = media_type_of(r.header("content-type"));
  PredictRequest p;
  if (type == "multipart/form-data") {
    p = from_multipart(r);
  } else if (type == "application/json") {
    p = from_json(r);
  } else {
    throw HttpError(
        415, "unsupported-media-type", "Unsupported Media Type",
        "send multipart/form-data or application/json, not '" + type.substr(0, 60) + "'");
  }
  apply_accept(r, p);
  return p;
}

void check_image_size(int w, int h, const Limits& limits) {
  if (w > limits.max_side || h > limits.max_side ||
      static_cast<long long>(w) * h > limits.max_pixels)
    throw HttpError(413, "too-large", "Content Too Large",
                    "the image is " + std::to_string(w) + "x" + std::to_string(h) +
                        ", over the limit of " + std::to_string(limits.max_pixels) +
                        " pixels and " + std::to_string(limits.max_side) + " per side");
}

void check_intrinsics(const Intrinsics& k, int w, int h, const Limits& limits) {
  try {
    validate_intrinsics(k, w, h, limits);
  } catch (const Error& e) {
    throw HttpError(422, "invalid-intrinsics", "Invalid intrinsics", e.what());
  }
}

void check_declared_size(const PredictRequest& req, const Limits& limits) {
  const cv::Size declared = io::declared_size(req.image);
  check_image_size(declared.width, declared.height, limits);
}

cv::Mat decode_image(const PredictRequest& req, const Limits& limits) {
  cv::Mat image;
  try {
    image = io::decode_rgb(req.image, "image");
  } catch (const Error& e) {
    throw HttpError(400, "undecodable-image", "Undecodable image", e.what());
  }
  check_image_size(image.cols, image.rows, limits);
  check_intrinsics(req.k, image.cols, image.rows, limits);
  return image;
}

}  // namespace camdepth::server
