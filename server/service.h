#pragma once
// The endpoints of camdepthd (proto/openapi.yaml) and their one route table. The service
// starts without a model: until set_scheduler() publishes one that has warmed up, predict and
// model answer 503 and readiness fails, while liveness and metrics answer.
//
// Thread-safety: the handlers run on the HTTP threads, any number at once.
#include <atomic>
#include <functional>
#include <future>
#include <optional>
#include <string>
#include <vector>

#include "server/config.h"
#include "server/http.h"
#include "server/metrics.h"
#include "server/scheduler.h"

namespace camdepth::server {

class Service {
 public:
  explicit Service(Config config);
  std::vector<Route> routes();
  void set_scheduler(Scheduler* s) { scheduler_.store(s); }
  void set_draining() { draining_.store(true); }
  Metrics& metrics() { return metrics_; }
  // Where /metrics reads the HTTP connections from; set before the server starts.
  void set_connection_counts(std::function<ConnectionCounts()> counts) {
    connection_counts_ = std::move(counts);
  }

 private:
  void predict(const HttpRequest& r, HttpResponse& res);
  void model(const HttpRequest& r, HttpResponse& res);
  void live(const HttpRequest& r, HttpResponse& res);
  void ready(const HttpRequest& r, HttpResponse& res);
  void prometheus(const HttpRequest& r, HttpResponse& res);
  void viewer(const HttpRequest& r, HttpResponse& res);  // the web page (web/viewer.html)

  // The Open Inference Protocol (KServe v2): server/open_inference.cpp.
  void v2_server(const HttpRequest& r, HttpResponse& res);
  void v2_live(const HttpRequest& r, HttpResponse& res);
  void v2_ready(const HttpRequest& r, HttpResponse& res);
  void v2_model(const HttpRequest& r, HttpResponse& res);
  void v2_infer(const HttpRequest& r, HttpResponse& res);
  std::vector<Route> v2_routes();

  void authorize(const HttpRequest& r) const;
  // A place among the requests in flight (max_in_flight), by the deadline or 504.
  void admit(std::optional<Scheduler::Admission>& admission, Scheduler& s,
             Clock::time_point deadline);
  // One image into the queue: 503 when it is full or no longer accepting.
  std::future<JobResult> submit_job(Scheduler& s, const cv::Mat& rgb, const Intrinsics& k,
                                    Clock::time_point deadline);
  // Its result by the deadline: 504 past it, 503 for a device failure, 422 for invalid input.
  JobResult wait_job(std::future<JobResult>& pending, Clock::time_point deadline);
  Scheduler& ready_scheduler() const;                      // throws 503 when not ready
  std::map<std::string, std::string> retry_after() const;  // the header of every 503
  Clock::time_point deadline_of(const HttpRequest& r, Clock::time_point arrival) const;

  Config config_;
  std::string token_;
  Metrics metrics_;
  std::atomic<Scheduler*> scheduler_{nullptr};
  std::atomic<bool> draining_{false};
  std::function<ConnectionCounts()> connection_counts_;
};

}  // namespace camdepth::server
