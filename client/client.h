#pragma once
// camdepth::Client: the C++ client of camdepthd (proto/openapi.yaml).
//
//   std::unique_ptr<camdepth::Client> client;
//   camdepth::Status s = camdepth::Client::Create({"http://127.0.0.1:8080"}, &client);
//   camdepth::PredictResult r;
//   if (s.ok()) s = client->predict(rgb, {500, 500, 320, 240}, {}, &r);
//   if (!s.ok()) std::cerr << s.message() << "\n";
//   cv::Mat inverse_depth = r.outputs["inverse_depth"].values;  // CV_32F, 1/m
//
// Every method returns a Status: ok, or the HTTP status with the problem body's title and
// detail, or http_status 0 for a transport failure (no connection, timeout).
//
// Thread-safety: a Client is immutable after Create; any number of threads may call its
// methods at once (each call opens its own connection).
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

// The library exports this API and nothing else (it is built with hidden visibility).
#define CAMDEPTH_CLIENT_API __attribute__((visibility("default")))

namespace camdepth {

struct CAMDEPTH_CLIENT_API Status {
  int http_status = 200;  // 0: the request never got an HTTP response
  std::string title, detail, type;
  bool ok() const { return http_status >= 200 && http_status < 300; }
  std::string message() const;  // one line for people
};

struct ClientOptions {
  std::string url = "http://127.0.0.1:8080";  // or https://HOST[:PORT]
  std::string token;                          // bearer token; empty: none
  std::string ca_file;  // HTTPS: the CA certificates to trust (PEM); empty: the system's
  double connect_timeout_s = 5;
  double timeout_s = 120;   // reading and writing one request
  int retries = 4;          // extra attempts after 503, a failed connection or an answer cut off
  double backoff_s = 0.25;  // doubled after each attempt, or the server's Retry-After
};

struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels of the image sent; centre of pixel i is i+0.5
};

struct PredictOptions {
  // inverse_depth, depth, confidence, normals, points, preview; empty: the server's default
  // (inverse_depth, confidence, normals).
  std::vector<std::string> outputs;
  std::string format = "exr";  // or png
  int deadline_ms = 0;         // > 0: lowers the server's deadline for this request
  std::string request_id;
};

struct OutputFile {
  std::string format, media_type, unit;  // as the server sent them
  double scale = 1;
  int width = 0, height = 0;
  std::string bytes;  // the file as encoded by the server
  // Decoded in the output's unit: CV_32F, CV_32FC3 (normals, RGB = x, y, z) or CV_8UC3 RGB
  // (preview); empty for points (a PLY file in bytes).
  cv::Mat values;
};

struct PredictResult {
  std::map<std::string, OutputFile> outputs;
  std::string request_id, model_id, model_version, device;
  CameraIntrinsics network_intrinsics;  // as the network used them after resizing
  int batch_size = 0;
  double queue_seconds = 0, inference_seconds = 0, total_seconds = 0;
};

struct Health {
  bool live = false, ready = false;
};

class CAMDEPTH_CLIENT_API Client {
 public:
  static Status Create(const ClientOptions& options, std::unique_ptr<Client>* client);
  ~Client();

  // rgb: CV_8UC3 in RGB order (sent as PNG).
  Status predict(const cv::Mat& rgb, const CameraIntrinsics& k, const PredictOptions& options,
                 PredictResult* result) const;
  // An already encoded image file (PNG, JPEG, TIFF, EXR...), sent as it is.
  Status predict_file(const std::string& encoded, const CameraIntrinsics& k,
                      const PredictOptions& options, PredictResult* result) const;
  Status health(Health* health) const;
  Status model(std::string* json) const;  // GET /v1/model, the JSON text

 private:
  Client() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace camdepth
