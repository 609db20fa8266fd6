// Writes the generated part of the fuzzers' seed corpus: small images in every format the
// daemon decodes, a tiny model file, and predict requests that carry them. The hand-written
// seeds (config files, calibration files, crash regressions) are in tests/fuzz/corpus/.
// usage: make_seeds OUT_DIR SOURCE_DIR
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "engine/architecture.h"
#include "engine/model.h"
#include "proto/wire.h"

namespace fs = std::filesystem;
using namespace camdepth;

namespace {

void write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string encode(const std::string& ext, const cv::Mat& m, std::vector<int> params = {}) {
  std::vector<uchar> buf;
  if (!cv::imencode(ext, m, buf, params)) throw std::runtime_error("cannot encode " + ext);
  return std::string(buf.begin(), buf.end());
}

// Odd sizes, so that no decoder sees only multiples of its block size.
std::vector<std::pair<std::string, std::string>> images() {
  cv::Mat bgr(5, 7, CV_8UC3), gray(9, 4, CV_8UC1), deep(3, 6, CV_16UC3), rgba(4, 4, CV_8UC4);
  cv::Mat hdr(6, 5, CV_32FC3);
  cv::randu(bgr, 0, 255);
  cv::randu(gray, 0, 255);
  cv::randu(deep, 0, 65535);
  cv::randu(rgba, 0, 255);
  cv::randu(hdr, 0.0, 4.0);
  return {{"rgb.png", encode(".png", bgr)},
          {"gray.png", encode(".png", gray)},
          {"deep.png", encode(".png", deep)},
          {"rgba.png", encode(".png", rgba)},
          {"rgb.jpg", encode(".jpg", bgr, {cv::IMWRITE_JPEG_QUALITY, 50})},
          {"progressive.jpg", encode(".jpg", bgr, {cv::IMWRITE_JPEG_PROGRESSIVE, 1})},
          {"gray.jpg", encode(".jpg", gray)},
          {"hdr.exr", encode(".exr", hdr)},
          {"deep.tiff", encode(".tiff", deep)},
          {"rgb.bmp", encode(".bmp", bgr)},
          {"rgb.ppm", encode(".ppm", bgr)},
          {"rgb.webp", encode(".webp", bgr)}};
}

// camdepth-small with every width cut to 4 or 8: a valid model file of a few kilobytes.
void tiny_models(const fs::path& out, const fs::path& source) {
  nlohmann::json arch = nlohmann::json::parse(std::ifstream(source / "models/arch/small.json"));
  arch["name"] = "fuzz-tiny";
  arch["encoder"]["stem"]["channels"] = 4;
  for (auto& stage : arch["encoder"]["stages"]) stage["width"] = 8;
  arch["decoder"]["skip_widths"] = {4, 4, 8, 8, 8};
  arch["decoder"]["widths"] = {4, 4, 4, 4};
  write(out / "architecture" / "tiny.json", arch.dump(1));
  fs::create_directories(out / "safetensors");
  const Model m = Model::random(Architecture::from_json(arch), 7);
  m.save((out / "safetensors" / "tiny-f32.safetensors").string(), false);
  m.save((out / "safetensors" / "tiny-f16.safetensors").string(), true);
}

std::string multipart(const std::string& image) {
  const std::string b = "fuzzboundary";
  std::string body;
  auto part = [&](const std::string& name, const std::string& value, const std::string& file) {
    body += "--" + b + "\r\nContent-Disposition: form-data; name=\"" + name + "\"" +
            (file.empty() ? "" : "; filename=\"" + file + "\"\r\nContent-Type: image/png") +
            "\r\n\r\n" + value + "\r\n";
  };
  part("image", image, "frame.png");
  part("fx", "5.6", "");
  part("fy", "5.6", "");
  part("cx", "3.5", "");
  part("cy", "2.5", "");
  part("outputs", "depth,confidence", "");
  part("format", "png", "");
  body += "--" + b + "--\r\n";
  return "POST /v1/predict HTTP/1.1\r\nHost: localhost\r\nContent-Type: multipart/form-data; "
         "boundary=" +
         b + "\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
}

std::string json_body(const std::string& image) {
  return nlohmann::json{{"image", proto::base64_encode(image)},
                        {"intrinsics", {{"fx", 5.6}, {"fy", 5.6}, {"cx", 3.5}, {"cy", 2.5}}},
                        {"outputs", {"depth", "normals"}},
                        {"format", "exr"}}
      .dump();
}

// The Open Inference Protocol's request in each of its forms: a header-length line, then the body.
void infer_requests(const fs::path& dir, const std::string& png) {
  using nlohmann::json;
  const json k = {{"name", "intrinsics"},
                  {"shape", {1, 4}},
                  {"datatype", "FP32"},
                  {"data", {5.6, 5.6, 3.5, 2.5}}};
  json pixels = json::array();
  for (int i = 0; i < 4 * 3 * 3; ++i) pixels.push_back(i * 7 % 256);
  const json uint8 = {
      {"name", "image"}, {"shape", {1, 3, 4, 3}}, {"datatype", "UINT8"}, {"data", pixels}};
  write(
      dir / "json-uint8.txt",
      "\n" +
          json{{"id", "42"}, {"inputs", {uint8, k}}, {"outputs", {{{"name", "normals"}}}}}.dump());
  write(dir / "json-bytes.txt", "\n" + json{{"inputs",
                                             {{{"name", "image"},
                                               {"shape", {1}},
                                               {"datatype", "BYTES"},
                                               {"data", {proto::base64_encode(png)}}},
                                              k}}}
                                           .dump());
  // Binary: the PNG as one BYTES element (its 4-byte little-endian length first), then the
  // intrinsics as four little-endian floats.
  const json header = {{"inputs",
                        {{{"name", "image"},
                          {"shape", {1}},
                          {"datatype", "BYTES"},
                          {"parameters", {{"binary_data_size", 4 + png.size()}}}},
                         {{"name", "intrinsics"},
                          {"shape", {1, 4}},
                          {"datatype", "FP32"},
                          {"parameters", {{"binary_data_size", 16}}}}}},
                       {"parameters", {{"binary_data_output", true}}}};
  const std::string text = header.dump();
  std::string binary;
  for (int b = 0; b < 4; ++b) binary += static_cast<char>(png.size() >> (8 * b) & 0xff);
  binary += png;
  const float floats[4] = {5.6f, 5.6f, 3.5f, 2.5f};
  binary.append(reinterpret_cast<const char*>(floats), sizeof floats);
  write(dir / "binary-bytes.txt", std::to_string(text.size()) + "\n" + text + binary);
}

void requests(const fs::path& out, const std::string& png) {
  const std::string body = json_body(png);
  write(out / "predict_json" / "plain.txt", "\n" + body);
  write(out / "predict_json" / "accept-exr.txt", "image/x-exr\n" + body);
  write(out / "predict_json" / "f-only.txt",
        "\n" + nlohmann::json{{"image", proto::base64_encode(png)},
                              {"intrinsics", {{"f", 5}, {"cx", 3}, {"cy", 2}}}}
                   .dump());
  infer_requests(out / "infer_request", png);
  const fs::path http = out / "http_request";
  write(http / "live.txt", "GET /v1/health/live HTTP/1.1\r\nHost: localhost\r\n\r\n");
  write(http / "multipart.txt", multipart(png));
  write(http / "json.txt",
        "POST /v1/predict HTTP/1.1\r\nContent-Type: application/json\r\n"
        "Content-Length: " +
            std::to_string(body.size()) + "\r\n\r\n" + body);
  char size[16];
  std::snprintf(size, sizeof size, "%zx", body.size());
  write(http / "chunked.txt",
        "POST /v1/predict HTTP/1.1\r\nContent-Type: application/json\r\n"
        "Transfer-Encoding: chunked\r\n\r\n" +
            std::string(size) + "\r\n" + body + "\r\n0\r\n\r\n");
  write(http / "keep-alive.txt",
        "GET /v1/health/live HTTP/1.1\r\n\r\nGET /v1/health/live "
        "HTTP/1.1\r\nConnection: close\r\n\r\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: make_seeds OUT_DIR SOURCE_DIR\n";
    return 2;
  }
  const fs::path out = argv[1];
  try {
    std::string png;
    for (const auto& [name, bytes] : images()) {
      write(out / "image_decode" / name, bytes);
      if (name == "rgb.png") png = bytes;
    }
    tiny_models(out, argv[2]);
    requests(out, png);
  } catch (const std::exception& e) {
    std::cerr << "make_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
