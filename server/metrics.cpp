#include "server/metrics.h"

#include <sstream>

namespace camdepth::server {
namespace {

const std::vector<double> kSecondBuckets = {0.005, 0.01, 0.025, 0.05, 0.1, 0.25,
                                            0.5,   1,    2.5,   5,    10,  30};

std::string number(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

std::string escape(const std::string& v) {
  std::string out;
  for (const char c : v) {
    if (c == '\\' || c == '"') out.push_back('\\');
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out.push_back(c);
  }
  return out;
}

std::string join_labels(const std::string& a, const std::string& b) {
  if (a.empty()) return b;
  return b.empty() ? a : a + "," + b;
}

}  // namespace

Histogram::Histogram(std::vector<double> upper_bounds)
    : bounds_(std::move(upper_bounds)), counts_(bounds_.size() + 1, 0) {}

void Histogram::observe(double v) {
  size_t i = 0;
  while (i < bounds_.size() && v > bounds_[i]) ++i;
  ++counts_[i];
  sum_ += v;
  ++count_;
}

std::string Histogram::render(const std::string& name, const std::string& labels) const {
  std::ostringstream s;
  uint64_t cumulative = 0;
  for (size_t i = 0; i <= bounds_.size(); ++i) {
    cumulative += counts_[i];
    const std::string le = i < bounds_.size() ? number(bounds_[i]) : "+Inf";
    s << name << "_bucket{" << join_labels(labels, "le=\"" + le + "\"") << "} " << cumulative
      << "\n";
  }
  const std::string braces = labels.empty() ? "" : "{" + labels + "}";
  s << name << "_sum" << braces << " " << number(sum_) << "\n";
  s << name << "_count" << braces << " " << count_ << "\n";
  return s.str();
}

Metrics::Metrics()
    : inference_seconds_(kSecondBuckets),
      queue_seconds_(kSecondBuckets),
      batch_sizes_({1, 2, 4, 8, 16, 32, 64}) {}

void Metrics::request(const std::string& endpoint, int status, double seconds) {
  const std::string name = endpoint.empty() ? "none" : endpoint;
  std::lock_guard<std::mutex> lock(mutex_);
  ++requests_[{name, status}];
  request_seconds_.try_emplace(name, kSecondBuckets).first->second.observe(seconds);
}

void Metrics::batch(int size, double inference_seconds, const std::vector<double>& queue_seconds) {
  std::lock_guard<std::mutex> lock(mutex_);
  batch_sizes_.observe(size);
  inference_seconds_.observe(inference_seconds);
  for (const double q : queue_seconds) queue_seconds_.observe(q);
}

std::string Metrics::render(int queue_depth, bool ready, const std::vector<std::string>& devices,
                            const ConnectionCounts& connections) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::ostringstream s;
  s << "# HELP camdepth_http_requests_total HTTP requests answered, by endpoint and status.\n"
    << "# TYPE camdepth_http_requests_total counter\n";
  for (const auto& [key, n] : requests_)
    s << "camdepth_http_requests_total{endpoint=\"" << escape(key.first) << "\",status=\""
      << key.second << "\"} " << n << "\n";
  s << "# HELP camdepth_http_request_duration_seconds Time from request to response.\n"
    << "# TYPE camdepth_http_request_duration_seconds histogram\n";
  for (const auto& [endpoint, h] : request_seconds_)
    s << h.render("camdepth_http_request_duration_seconds",
                  "endpoint=\"" + escape(endpoint) + "\"");
  s << "# HELP camdepth_inference_duration_seconds Time of one batch on a device.\n"
    << "# TYPE camdepth_inference_duration_seconds histogram\n"
    << inference_seconds_.render("camdepth_inference_duration_seconds", "")
    << "# HELP camdepth_queue_wait_seconds Time a request waited in the queue.\n"
    << "# TYPE camdepth_queue_wait_seconds histogram\n"
    << queue_seconds_.render("camdepth_queue_wait_seconds", "")
    << "# HELP camdepth_batch_size Requests run together in one batch.\n"
    << "# TYPE camdepth_batch_size histogram\n"
    << batch_sizes_.render("camdepth_batch_size", "")
    << "# HELP camdepth_queue_depth Requests waiting in the queue.\n"
    << "# TYPE camdepth_queue_depth gauge\ncamdepth_queue_depth " << queue_depth << "\n"
    << "# HELP camdepth_ready 1 when the model is loaded, warmed up and accepting requests.\n"
    << "# TYPE camdepth_ready gauge\ncamdepth_ready " << (ready ? 1 : 0) << "\n"
    << "# HELP camdepth_http_connections_open HTTP connections open now.\n"
    << "# TYPE camdepth_http_connections_open gauge\ncamdepth_http_connections_open "
    << connections.open << "\n"
    << "# HELP camdepth_http_connections_total HTTP connections, served or refused at a "
       "connection limit.\n"
    << "# TYPE camdepth_http_connections_total counter\n"
    << "camdepth_http_connections_total{outcome=\"served\"} " << connections.accepted << "\n"
    << "camdepth_http_connections_total{outcome=\"refused\"} " << connections.refused << "\n"
    << "# HELP camdepth_http_request_timeouts_total Requests that did not arrive whole within "
       "request_timeout_s.\n"
    << "# TYPE camdepth_http_request_timeouts_total counter\n"
    << "camdepth_http_request_timeouts_total " << connections.read_timeouts << "\n"
    << "# HELP camdepth_http_rate_limited_total Requests refused over a client's request "
       "rate.\n"
    << "# TYPE camdepth_http_rate_limited_total counter\n"
    << "camdepth_http_rate_limited_total " << connections.rate_limited << "\n"
    << "# HELP camdepth_device_info The OpenCL device of each worker.\n"
    << "# TYPE camdepth_device_info gauge\n";
  for (size_t i = 0; i < devices.size(); ++i)
    s << "camdepth_device_info{worker=\"" << i << "\",device=\"" << escape(devices[i]) << "\"} 1\n";
  return s.str();
}

}  // namespace camdepth::server
