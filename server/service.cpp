#include "server/service.h"

#include <nlohmann/json.hpp>
#include <optional>

#include "engine/error.h"
#include "io/maps.h"
#include "proto/wire.h"
#include "server/predict_request.h"
#include "server/viewer.h"

namespace camdepth::server {
namespace {

using nlohmann::json;

json working_resolution_json(const WorkingResolution& r) {
  if (r.fixed_width > 0) return {{"width", r.fixed_width}, {"height", r.fixed_height}};
  return {{"longest_side", r.longest_side}};
}

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

json size_json(int w, int h) { return {{"width", w}, {"height", h}}; }

// body's text with its "outputs": null replaced by the encoded outputs, their base64 written
// into the text directly (see proto/wire.h). The text is sized once, and each file is freed
// as soon as it is copied, so the files are not held twice over.
std::string body_with_outputs(const json& body, std::vector<io::EncodedOutput>& encoded) {
  const std::string head = body.dump();
  // A quote inside a string is escaped, so this text occurs once: as the member.
  const std::string member = "\"outputs\":";
  const size_t value_at = head.find(member + "null") + member.size();
  std::vector<std::string> names;
  std::vector<json> metas;
  size_t size = head.size() + 2;
  for (const io::EncodedOutput& e : encoded) {
    const io::OutputInfo& oi = io::info(e.output);
    names.push_back(json(oi.name).dump() + ":");
    metas.push_back({{"format", e.format},
                     {"media_type", e.media_type},
                     {"unit", oi.unit},
                     {"scale", e.scale},
                     {"width", e.width},
                     {"height", e.height}});
    size += names.back().size() + proto::object_with_data_size(metas.back(), e.bytes.size()) + 1;
  }
  std::string text;
  text.reserve(size);
  text.append(head, 0, value_at);
  text += "{";
  for (size_t i = 0; i < encoded.size(); ++i) {
    if (i > 0) text += ",";
    text += names[i];
    proto::append_object_with_data(text, metas[i], encoded[i].bytes);
    std::string().swap(encoded[i].bytes);
  }
  text += "}";
  text.append(head, value_at + 4);  // after "null"
  return text;
}

// Takes the same time whatever the bytes sent, so that the token cannot be guessed byte by
// byte from response times; only whether the lengths match shows.
bool same_secret(const std::string& sent, const std::string& expected) {
  unsigned char diff = sent.size() == expected.size() ? 0 : 1;
  for (size_t i = 0; i < expected.size(); ++i)
    diff |= static_cast<unsigned char>(expected[i] ^ (i < sent.size() ? sent[i] : 0));
  return diff == 0;
}

}  // namespace

Service::Service(Config config) : config_(std::move(config)) {
  if (!config_.token_file.empty()) token_ = read_token(config_.token_file);
}

std::vector<Route> Service::routes() {
  auto bind = [this](void (Service::*m)(const HttpRequest&, HttpResponse&)) {
    return [this, m](const HttpRequest& r, HttpResponse& res) { (this->*m)(r, res); };
  };
  std::vector<Route> routes = {
      {"POST", "/v1/predict", "predict", bind(&Service::predict)},
      {"POST", "/predict", "predict", bind(&Service::predict)},
      {"GET", "/v1/model", "model", bind(&Service::model)},
      {"GET", "/v1/health/live", "live", bind(&Service::live), false},
      {"GET", "/v1/health/ready", "ready", bind(&Service::ready), false},
      {"GET", "/metrics", "metrics", bind(&Service::prometheus)},
      {"GET", "/", "viewer", bind(&Service::viewer)},
  };
  for (Route& r : v2_routes()) routes.push_back(std::move(r));
  return routes;
}

void Service::authorize(const HttpRequest& r) const {
  if (token_.empty()) return;
  if (same_secret(r.header("authorization"), "Bearer " + token_)) return;
  throw HttpError(401, "unauthorized", "Unauthorized",
                  r.header("authorization").empty() ? "a bearer token is required"
                                                    : "the bearer token is wrong",
                  {{"WWW-Authenticate", "Bearer realm=\"camdepth\""}});
}

std::map<std::string, std::string> Service::retry_after() const {
  return {{"Retry-After", std::to_string(config_.retry_after_s)}};
}

Scheduler& Service::ready_scheduler() const {
  Scheduler* s = scheduler_.load();
  if (draining_.load())
    throw HttpError(503, "unavailable", "Service Unavailable", "the service is shutting down",
                    retry_after());
  if (!s || !s->ready())
    throw HttpError(503, "unavailable", "Service Unavailable",
                    s ? s->why_not_ready() : "the model is not ready yet", retry_after());
  return *s;
}

Clock::time_point Service::deadline_of(const HttpRequest& r, Clock::time_point arrival) const {
  int ms = config_.deadline_ms;
  const std::string sent = r.header("x-deadline-ms");
  if (!sent.empty()) {
    char* end = nullptr;
    const long v = std::strtol(sent.c_str(), &end, 10);
    if (*end != '\0' || v <= 0)
      throw HttpError(400, "malformed-request", "Bad Request",
                      std::string(proto::kDeadlineHeader) + " must be a positive integer");
    ms = static_cast<int>(std::min<long>(v, ms));
  }
  return arrival + std::chrono::milliseconds(ms);
}

void Service::admit(std::optional<Scheduler::Admission>& admission, Scheduler& s,
                    Clock::time_point deadline) {
  try {
    admission.emplace(s, deadline);
  } catch (const DeadlineExceeded& e) {
    throw HttpError(504, "deadline-exceeded", "Deadline exceeded", e.what());
  }
}

std::future<JobResult> Service::submit_job(Scheduler& s, const cv::Mat& rgb, const Intrinsics& k,
                                           Clock::time_point deadline) {
  try {
    return s.submit(rgb, k, deadline);
  } catch (const QueueFull& e) {
    throw HttpError(503, "queue-full", "Service Unavailable", e.what(), retry_after());
  } catch (const NotAccepting& e) {
    throw HttpError(503, "unavailable", "Service Unavailable", e.what(), retry_after());
  }
}

JobResult Service::wait_job(std::future<JobResult>& pending, Clock::time_point deadline) {
  if (pending.wait_until(deadline) != std::future_status::ready)
    throw HttpError(504, "deadline-exceeded", "Deadline exceeded",
                    "no result within the request's deadline");
  try {
    return pending.get();
  } catch (const DeadlineExceeded& e) {
    throw HttpError(504, "deadline-exceeded", "Deadline exceeded", e.what());
  } catch (const Error& e) {
    // A device failure is the server's, and passing: the worker recovers or is rebuilt
    // (server/scheduler.h), so the client is told to retry.
    if (e.kind() == ErrorKind::kDevice)
      throw HttpError(503, "device-error", "Service Unavailable",
                      std::string("the device failed while running this request: ") + e.what(),
                      retry_after());
    if (e.kind() != ErrorKind::kInvalidArgument) throw;
    throw HttpError(422, "invalid-input", "Invalid input", e.what());
  }
}

void Service::predict(const HttpRequest& r, HttpResponse& res) {
  const auto arrival = Clock::now();
  authorize(r);
  Scheduler& scheduler = ready_scheduler();
  const Clock::time_point deadline = deadline_of(r, arrival);
  const PredictRequest req = parse_predict(r);

  const Limits limits = image_limits(config_);
  check_declared_size(req, limits);
  std::optional<Scheduler::Admission> admission;  // until the response is built
  admit(admission, scheduler, deadline);
  std::optional<Scheduler::Arrival> arriving;
  arriving.emplace(scheduler);  // until submitted: a worker may wait for this request's batch
  cv::Mat image = decode_image(req, limits);
  res.log_note = std::to_string(image.cols) + "x" + std::to_string(image.rows);

  std::future<JobResult> pending = submit_job(scheduler, image, req.k, deadline);
  arriving.reset();
  JobResult result = wait_job(pending, deadline);

  std::vector<io::EncodedOutput> encoded;
  for (const io::Output o : req.outputs)
    encoded.push_back(io::encode(result.prediction, image, o, req.format, config_.png_level));
  // The maps and the image go before the body is built, so that a request never holds its
  // maps and its response body at once (see docs/PERFORMANCE.md, Memory).
  const Geometry g = result.prediction.geometry;
  const cv::Size image_size = image.size();
  result.prediction = {};
  image.release();
  const double total = seconds_since(arrival);
  const std::string timing = "queue;dur=" + std::to_string(result.queue_seconds * 1000) +
                             ", inference;dur=" + std::to_string(result.inference_seconds * 1000) +
                             ", total;dur=" + std::to_string(total * 1000);
  res.headers["Server-Timing"] = timing;
  if (req.raw_media_type) {
    res.content_type = *req.raw_media_type;
    res.body = std::move(encoded.front().bytes);
    return;
  }
  const std::shared_ptr<const Engine> engine = scheduler.engine();
  const EngineInfo& info = engine->info();
  const json body = {{"request_id", r.id},
                     {"model", {{"id", info.model_id}, {"version", info.model_version}}},
                     {"device", result.device},
                     {"image", size_json(image_size.width, image_size.height)},
                     {"intrinsics",
                      {{"received", proto::intrinsics_json(g.image_intrinsics)},
                       {"network", proto::intrinsics_json(g.network_intrinsics)}}},
                     {"network_input",
                      {{"width", g.valid_width},
                       {"height", g.valid_height},
                       {"padded_width", g.padded_width},
                       {"padded_height", g.padded_height}}},
                     {"batch_size", result.batch_size},
                     {"outputs", nullptr},
                     {"timings",
                      {{"queue_seconds", result.queue_seconds},
                       {"inference_seconds", result.inference_seconds},
                       {"total_seconds", seconds_since(arrival)}}}};
  res.body = body_with_outputs(body, encoded);
}

void Service::model(const HttpRequest& r, HttpResponse& res) {
  authorize(r);
  const Scheduler& scheduler = ready_scheduler();
  const std::shared_ptr<const Engine> engine = scheduler.engine();
  const EngineInfo& info = engine->info();
  const Architecture& a = engine->architecture();
  json outputs = json::array();
  for (const io::OutputInfo& oi : io::output_table())
    outputs.push_back({{"name", oi.name}, {"unit", oi.unit}, {"png_scale", oi.png_scale}});
  json devices = json::array();
  for (const auto& e : scheduler.engines())
    devices.push_back({{"name", e->info().device_name}, {"type", e->info().device_type}});
  res.body = json{
      {"id", info.model_id},
      {"version", info.model_version},
      {"architecture",
       {{"name", a.name},
        {"parameters", info.parameters},
        {"camconv", a.camconv},
        {"levels", a.levels()},
        {"focal_normalization",
         a.focal_normalization ? json(*a.focal_normalization) : json(nullptr)},
        {"size_multiple", a.size_multiple}}},
      {"working_resolution", working_resolution_json(engine->resolution())},
      {"limits",
       {{"max_body_bytes", config_.max_body_bytes},
        {"max_pixels", config_.max_pixels},
        {"max_side", config_.max_side},
        {"queue_depth", config_.queue_depth},
        {"max_batch", config_.max_batch},
        {"batch_wait_ms", config_.batch_wait_ms},
        {"deadline_ms", config_.deadline_ms}}},
      {"outputs", outputs},
      {"formats", {"exr", "png"}},
      {"devices",
       devices}}.dump();
}

void Service::viewer(const HttpRequest&, HttpResponse& res) {
  res.content_type = "text/html; charset=utf-8";
  // The page runs its own inline script and talks only to this daemon.
  res.headers["Content-Security-Policy"] =
      "default-src 'self'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
      "img-src 'self' blob: data:";
  res.body = viewer_page();
}

void Service::live(const HttpRequest&, HttpResponse& res) { res.body = R"({"status":"live"})"; }

void Service::ready(const HttpRequest&, HttpResponse& res) {
  ready_scheduler();
  res.body = R"({"status":"ready"})";
}

void Service::prometheus(const HttpRequest&, HttpResponse& res) {
  Scheduler* s = scheduler_.load();
  std::vector<std::string> devices;
  if (s)
    for (const auto& e : s->engines()) devices.push_back(e->info().device_name);
  res.content_type = "text/plain; version=0.0.4";
  const ConnectionCounts connections =
      connection_counts_ ? connection_counts_() : ConnectionCounts{};
  res.body = metrics_.render(s ? s->depth() : 0, s && s->ready() && !draining_.load(), devices,
                             connections);
}

}  // namespace camdepth::server
