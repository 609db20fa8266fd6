#include "server/scheduler.h"

#include <malloc.h>

#include <algorithm>
#include <cstdio>
#include <opencv2/core.hpp>

#include "engine/error.h"

namespace camdepth::server {
namespace {

const char* const kNoWorkingDevice = "no worker has a working device: its engine is being rebuilt";

// What a device failure said, or "" for any other failure.
std::string device_failure(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const Error& e) {
    return e.kind() == ErrorKind::kDevice ? e.what() : "";
  } catch (...) {
    return "";
  }
}

}  // namespace

struct Scheduler::Job {
  cv::Mat image;
  Intrinsics k;
  std::tuple<int, int> network_size;  // jobs batch together when their padded sizes match
  Clock::time_point enqueued, deadline;
  std::promise<JobResult> result;
};

Scheduler::Scheduler(std::vector<std::unique_ptr<Engine>> engines, SchedulerOptions options,
                     BatchObserver observer, EngineFactory rebuild)
    : rebuild_(std::move(rebuild)), options_(options), observer_(std::move(observer)) {
  for (auto& e : engines) engines_.push_back(std::move(e));
  healthy_.assign(engines_.size(), true);
  beats_.assign(engines_.size(), Clock::now());
}

std::shared_ptr<const Engine> Scheduler::engine() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return engines_.front();
}

std::vector<std::shared_ptr<const Engine>> Scheduler::engines() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {engines_.begin(), engines_.end()};
}

Scheduler::~Scheduler() { shutdown(); }

void Scheduler::warm_up(int width, int height, const Intrinsics& k) {
  const cv::Mat grey(height, width, CV_8UC3, cv::Scalar(128, 128, 128));
  for (const auto& e : engines_) e->predict(grey, k);
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_) return;
  for (size_t i = 0; i < engines_.size(); ++i) workers_.emplace_back([this, i] { work(i); });
  accepting_ = true;
}

Scheduler::Arrival::Arrival(Scheduler& s) : scheduler_(s) {
  std::lock_guard<std::mutex> lock(s.mutex_);
  ++s.arriving_;
}

Scheduler::Arrival::~Arrival() {
  {
    std::lock_guard<std::mutex> lock(scheduler_.mutex_);
    --scheduler_.arriving_;
  }
  scheduler_.wake_.notify_all();  // a worker waiting for this one may stop waiting
}

Scheduler::Admission::Admission(Scheduler& s, Clock::time_point deadline) : scheduler_(s) {
  std::unique_lock<std::mutex> lock(s.mutex_);
  // While stopping, let it through: submit() then answers NotAccepting.
  if (!s.admissible_.wait_until(
          lock, deadline, [&s] { return s.in_flight_ < s.options_.max_in_flight || s.stopping_; }))
    throw DeadlineExceeded("the deadline passed while " + std::to_string(s.options_.max_in_flight) +
                           " other requests were in progress");
  ++s.in_flight_;
}

Scheduler::Admission::~Admission() {
  {
    std::lock_guard<std::mutex> lock(scheduler_.mutex_);
    --scheduler_.in_flight_;
  }
  scheduler_.admissible_.notify_one();
}

std::future<JobResult> Scheduler::submit(const cv::Mat& rgb, const Intrinsics& k,
                                         Clock::time_point deadline) {
  auto job = std::make_unique<Job>();
  job->image = rgb;
  job->k = k;
  const Geometry g = engine()->geometry_for(rgb.cols, rgb.rows, k);
  job->network_size = {g.padded_width, g.padded_height};
  job->enqueued = Clock::now();
  job->deadline = deadline;
  std::future<JobResult> f = job->result.get_future();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!accepting_)
      throw NotAccepting(stopping_ ? "the service is shutting down" : "the model is not ready");
    if (std::find(healthy_.begin(), healthy_.end(), true) == healthy_.end())
      throw NotAccepting(kNoWorkingDevice);
    if (static_cast<int>(queue_.size()) >= options_.queue_depth)
      throw QueueFull("the request queue is full (" + std::to_string(options_.queue_depth) +
                      " requests)");
    queue_.push_back(std::move(job));
  }
  wake_.notify_one();
  return f;
}

std::vector<std::unique_ptr<Scheduler::Job>> Scheduler::take_batch(
    std::unique_lock<std::mutex>& lock, size_t worker) {
  std::vector<std::unique_ptr<Job>> batch;
  while (batch.empty()) {
    beats_[worker] = Clock::now();
    if (queue_.empty()) {
      if (stopping_) return batch;
      wake_.wait_for(lock, std::chrono::milliseconds(250));
      trim_when_idle(lock);
      continue;
    }
    batch.push_back(std::move(queue_.front()));
    queue_.pop_front();
    if (batch.front()->deadline < Clock::now()) {
      batch.front()->result.set_exception(std::make_exception_ptr(
          DeadlineExceeded("the deadline passed while the request was queued")));
      batch.clear();
    }
  }
  // Fill the batch with queued jobs of the same network size, waiting a little for more while
  // requests are still arriving.
  const auto fill_until = Clock::now() + options_.batch_wait;
  while (static_cast<int>(batch.size()) < options_.max_batch) {
    const auto same = std::find_if(queue_.begin(), queue_.end(), [&](const auto& j) {
      return j->network_size == batch.front()->network_size && j->deadline >= Clock::now();
    });
    if (same != queue_.end()) {
      batch.push_back(std::move(*same));
      queue_.erase(same);
      continue;
    }
    if (stopping_ || arriving_ == 0 ||
        wake_.wait_until(lock, fill_until) == std::cv_status::timeout)
      break;
  }
  return batch;
}

void Scheduler::run_batch(size_t worker, std::vector<std::unique_ptr<Job>> batch) {
  const auto start = Clock::now();
  std::vector<cv::Mat> images;
  std::vector<Intrinsics> ks;
  std::vector<double> waits;
  for (const auto& j : batch) {
    images.push_back(j->image);
    ks.push_back(j->k);
    waits.push_back(std::chrono::duration<double>(start - j->enqueued).count());
  }
  std::shared_ptr<Engine> engine;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    engine = engines_[worker];
  }
  std::vector<Prediction> out;
  try {
    out = engine->predict_batch(images, ks);
  } catch (...) {
    if (batch.size() > 1) {
      // One job's failure must not fail the others: run each on its own.
      for (auto& j : batch) {
        std::vector<std::unique_ptr<Job>> single;
        single.push_back(std::move(j));
        run_batch(worker, std::move(single));
      }
      return;
    }
    batch.front()->result.set_exception(std::current_exception());
    const std::string failure = device_failure(std::current_exception());
    if (!failure.empty()) recover(worker, failure);
    return;
  }
  // The engine may split a batch into passes (same padded size, different valid sizes): each
  // request and the metrics get the pass it really ran in.
  std::vector<std::vector<double>> run_waits;
  std::vector<std::pair<int, double>> runs;  // size, seconds
  for (size_t i = 0; i < batch.size(); ++i) {
    const Prediction& p = out[i];
    if (p.batch_run >= static_cast<int>(runs.size())) {
      runs.resize(p.batch_run + 1);
      run_waits.resize(p.batch_run + 1);
    }
    runs[p.batch_run] = {p.batch_size, p.run_seconds};
    run_waits[p.batch_run].push_back(waits[i]);
  }
  // Metrics first: a client that has its answer must find its batch counted in /metrics
  // (the flake of MixedValidSizesAreReportedAsTheyRan, seen under TSan's slower threads).
  if (observer_)
    for (size_t r = 0; r < runs.size(); ++r) observer_(runs[r].first, runs[r].second, run_waits[r]);
  for (size_t i = 0; i < batch.size(); ++i) {
    const int size = out[i].batch_size;
    const double seconds = out[i].run_seconds;
    batch[i]->result.set_value(
        JobResult{std::move(out[i]), waits[i], seconds, size, engine->info().device_name});
  }
}

void Scheduler::trim_when_idle(std::unique_lock<std::mutex>& lock) {
  // camdepthd keeps freed blocks in the heap so that a burst of requests reuses its pages
  // (server/heap.cpp); once the service has been idle a while, they go back to the system.
  if (!trim_pending_ || in_flight_ > 0 || !queue_.empty() ||
      Clock::now() - last_batch_end_ < options_.idle_trim_after)
    return;
  trim_pending_ = false;
  lock.unlock();
  malloc_trim(0);
  lock.lock();
}

void Scheduler::work(size_t worker) {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    std::vector<std::unique_ptr<Job>> batch = take_batch(lock, worker);
    if (batch.empty()) return;  // stopping and nothing left
    lock.unlock();
    run_batch(worker, std::move(batch));
    lock.lock();
    beats_[worker] = last_batch_end_ = Clock::now();
    trim_pending_ = true;
  }
}

void Scheduler::shutdown() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    accepting_ = false;
    stopping_ = true;
  }
  wake_.notify_all();
  admissible_.notify_all();
  for (std::thread& t : workers_)
    if (t.joinable()) t.join();
  workers_.clear();
}

bool Scheduler::ready() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return accepting_ && std::find(healthy_.begin(), healthy_.end(), true) != healthy_.end();
}

std::string Scheduler::why_not_ready() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_) return "the service is shutting down";
  if (!accepting_) return "the model is not ready yet";
  if (std::find(healthy_.begin(), healthy_.end(), true) == healthy_.end()) return kNoWorkingDevice;
  return "";
}

namespace {

// One small prediction: whether the engine's device still runs.
bool runs(const Engine& e) {
  try {
    e.predict(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(128)), {50, 50, 32, 24});
    return true;
  } catch (const Error&) {
    return false;
  }
}

}  // namespace

void Scheduler::recover(size_t worker, const std::string& what) {
  std::shared_ptr<Engine> engine;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    engine = engines_[worker];
  }
  if (runs(*engine)) return;  // a passing failure (one enqueue, one allocation)
  std::fprintf(stderr, "camdepthd: worker %zu: its device failed (%s); rebuilding its engine\n",
               worker, what.c_str());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    healthy_[worker] = false;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_ && rebuild_) {
    beats_[worker] = Clock::now();
    lock.unlock();
    std::shared_ptr<Engine> fresh;
    try {
      fresh = rebuild_(worker);
      if (!runs(*fresh)) throw Error(ErrorKind::kDevice, "the rebuilt engine does not run");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "camdepthd: worker %zu: rebuilding failed: %s; retrying in 2 s\n",
                   worker, e.what());
      fresh.reset();
    }
    lock.lock();
    if (fresh) {
      engines_[worker] = std::move(fresh);
      healthy_[worker] = true;
      std::fprintf(stderr, "camdepthd: worker %zu: engine rebuilt, back in service\n", worker);
      return;
    }
    wake_.wait_for(lock, std::chrono::seconds(2), [&] { return stopping_; });
  }
}

int Scheduler::depth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(queue_.size());
}

Clock::time_point Scheduler::heartbeat() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return *std::min_element(beats_.begin(), beats_.end());
}

}  // namespace camdepth::server
