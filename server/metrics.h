#pragma once
// Prometheus metrics of camdepthd, in base units (seconds, totals), rendered in the text
// exposition format at GET /metrics.
//
// Thread-safety: every method may be called from any thread.
#include <array>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "server/connections.h"

namespace camdepth::server {

class Histogram {
 public:
  explicit Histogram(std::vector<double> upper_bounds);
  void observe(double v);
  // Lines of a histogram named `name` with extra labels `labels` ("" or `a="b"`).
  std::string render(const std::string& name, const std::string& labels) const;

 private:
  std::vector<double> bounds_;
  std::vector<uint64_t> counts_;  // per bucket, not cumulative
  double sum_ = 0;
  uint64_t count_ = 0;
};

class Metrics {
 public:
  Metrics();
  void request(const std::string& endpoint, int status, double seconds);
  void batch(int size, double inference_seconds, const std::vector<double>& queue_seconds);
  // Rendered with the live values the caller passes in.
  std::string render(int queue_depth, bool ready, const std::vector<std::string>& devices,
                     const ConnectionCounts& connections) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::pair<std::string, int>, uint64_t> requests_;
  std::map<std::string, Histogram> request_seconds_;
  Histogram inference_seconds_, queue_seconds_, batch_sizes_;
};

}  // namespace camdepth::server
