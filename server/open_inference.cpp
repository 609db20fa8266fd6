// The Open Inference Protocol (KServe v2, also Triton's HTTP API), so that its clients and tools
// call camdepth as they call any model server: the model "camdepth" takes
//   image       UINT8 [N,H,W,3] (RGB), or BYTES [N] holding encoded images (PNG, JPEG, ...);
//   intrinsics  FP32 [N,4]: fx, fy, cx, cy in pixels of the image (pixel centres at i + 0.5);
// and gives inverse_depth FP32 [N,H,W] (1/m), confidence FP32 [N,H,W] and normals FP32
// [N,H,W,3]. Tensors come as JSON "data" or, with the binary tensor data extension, as bytes
// after the JSON header (Inference-Header-Content-Length). Errors are {"error": "..."}, as the
// protocol has them.
#include <nlohmann/json.hpp>
#include <optional>

#include "cli/command_line.h"
#include "server/infer_request.h"
#include "server/service.h"

namespace camdepth::server {
namespace {

using nlohmann::json;

constexpr const char* kModelName = "camdepth";

// The protocol's error body for any HttpError a handler throws.
std::function<void(const HttpRequest&, HttpResponse&)> with_protocol_errors(
    std::function<void(const HttpRequest&, HttpResponse&)> handler) {
  return [handler = std::move(handler)](const HttpRequest& r, HttpResponse& res) {
    try {
      handler(r, res);
    } catch (const HttpError& e) {
      res = HttpResponse{};
      res.status = e.status;
      res.headers = e.headers;
      res.body = json{{"error", e.what()}}.dump();
    }
  };
}

// A health answer: the status alone, with an empty body (200 true, 400 false).
void health_answer(HttpResponse& res, bool yes) {
  res.status = yes ? 200 : 400;
  res.content_type = "text/plain";
  res.body.clear();
}

const cv::Mat& map_of(const Prediction& p, const std::string& name) {
  return name == "inverse_depth" ? p.inverse_depth
         : name == "confidence"  ? p.confidence
                                 : p.normals;
}

// One output tensor over the batch: its JSON description, and its float32 bytes when binary.
json output_tensor(const std::vector<JobResult>& results, const InferOutput& o,
                   std::string& binary) {
  const cv::Mat& first = map_of(results.front().prediction, o.name);
  std::vector<int64_t> shape = {static_cast<int64_t>(results.size()), first.rows, first.cols};
  if (first.channels() == 3) shape.push_back(3);
  json tensor = {{"name", o.name}, {"datatype", "FP32"}, {"shape", shape}};
  size_t bytes = 0;
  json data = json::array();
  for (const JobResult& r : results) {
    const cv::Mat m = map_of(r.prediction, o.name).clone();  // continuous
    const auto* values = reinterpret_cast<const float*>(m.data);
    const size_t count = m.total() * m.channels();
    if (o.binary) {
      binary.append(reinterpret_cast<const char*>(values), count * sizeof(float));
      bytes += count * sizeof(float);
    } else {
      for (size_t i = 0; i < count; ++i) data.push_back(values[i]);
    }
  }
  if (o.binary)
    tensor["parameters"] = {{"binary_data_size", bytes}};
  else
    tensor["data"] = std::move(data);
  return tensor;
}

json tensor_metadata(const char* name, const char* datatype, std::vector<int64_t> shape) {
  return {{"name", name}, {"datatype", datatype}, {"shape", shape}};
}

}  // namespace

std::vector<Route> Service::v2_routes() {
  auto bind = [this](void (Service::*m)(const HttpRequest&, HttpResponse&)) {
    return with_protocol_errors(
        [this, m](const HttpRequest& r, HttpResponse& res) { (this->*m)(r, res); });
  };
  return {
      {"GET", "/v2", "v2_server", bind(&Service::v2_server)},
      {"GET", "/v2/health/live", "v2_live", bind(&Service::v2_live), false},
      {"GET", "/v2/health/ready", "v2_ready", bind(&Service::v2_ready), false},
      {"GET", "/v2/models/camdepth", "v2_model", bind(&Service::v2_model)},
      {"GET", "/v2/models/camdepth/ready", "v2_model_ready", bind(&Service::v2_ready), false},
      {"POST", "/v2/models/camdepth/infer", "v2_infer", bind(&Service::v2_infer)},
  };
}

void Service::v2_server(const HttpRequest&, HttpResponse& res) {
  res.body = json{{"name", "camdepthd"},
                  {"version", cli::version()},
                  {"extensions", {"binary_tensor_data"}}}
                 .dump();
}

void Service::v2_live(const HttpRequest&, HttpResponse& res) { health_answer(res, true); }

void Service::v2_ready(const HttpRequest&, HttpResponse& res) {
  const Scheduler* s = scheduler_.load();
  health_answer(res, s && s->ready() && !draining_.load());
}

void Service::v2_model(const HttpRequest& r, HttpResponse& res) {
  authorize(r);
  const std::shared_ptr<const Engine> engine = ready_scheduler().engine();
  res.body = json{{"name", kModelName},
                  {"versions", {engine->info().model_version}},
                  {"platform", "camdepth"},
                  {"inputs",
                   {tensor_metadata("image", "UINT8", {-1, -1, -1, 3}),
                    tensor_metadata("intrinsics", "FP32", {-1, 4})}},
                  {"outputs",
                   {tensor_metadata("inverse_depth", "FP32", {-1, -1, -1}),
                    tensor_metadata("confidence", "FP32", {-1, -1, -1}),
                    tensor_metadata("normals", "FP32", {-1, -1, -1, 3})}}}
                 .dump();
}

void Service::v2_infer(const HttpRequest& r, HttpResponse& res) {
  const auto arrival = Clock::now();
  authorize(r);
  Scheduler& scheduler = ready_scheduler();
  const Clock::time_point deadline = deadline_of(r, arrival);
  const InferRequest req = read_infer_request(r, config_.max_batch);

  std::optional<Scheduler::Admission> admission;
  admit(admission, scheduler, deadline);
  std::optional<Scheduler::Arrival> arriving;
  arriving.emplace(scheduler);
  const std::vector<cv::Mat> images = decode_infer_images(req, image_limits(config_));
  res.log_note = std::to_string(images.size()) + "x" + std::to_string(images.front().cols) + "x" +
                 std::to_string(images.front().rows);
  std::vector<std::future<JobResult>> pending;
  for (size_t i = 0; i < images.size(); ++i)
    pending.push_back(submit_job(scheduler, images[i], req.intrinsics[i], deadline));
  arriving.reset();
  std::vector<JobResult> results;
  for (std::future<JobResult>& p : pending) results.push_back(wait_job(p, deadline));

  json body = {{"model_name", kModelName},
               {"model_version", scheduler.engine()->info().model_version},
               {"outputs", json::array()}};
  if (req.header->contains("id")) body["id"] = (*req.header)["id"];
  std::string tensors;
  bool any_binary = false;
  for (const InferOutput& o : req.outputs) {
    body["outputs"].push_back(output_tensor(results, o, tensors));
    any_binary = any_binary || o.binary;
  }
  res.body = body.dump();
  if (any_binary) {
    res.headers["Inference-Header-Content-Length"] = std::to_string(res.body.size());
    res.content_type = "application/octet-stream";
    res.body += tensors;
  }
}

}  // namespace camdepth::server
