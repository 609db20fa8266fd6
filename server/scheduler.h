#pragma once
// The request queue and its workers: every lock of the inference side lives here (the HTTP
// side's are in server/connections.* and server/http_socket.*).
//
// A bounded FIFO of jobs; one worker thread per engine (one engine per OpenCL device in use).
// A worker takes the oldest job and, when more jobs of the same network input size are queued,
// runs up to max_batch of them as one batch, waiting at most batch_wait for the batch to fill,
// and only while other requests are on their way (see Arrival): a lone request waits for
// nothing.
// A job whose deadline passes in the queue is failed without running. At most max_in_flight
// requests hold their decoded image, maps and encoded outputs at once (see Admission), so the
// daemon's memory does not grow with the number of connections. shutdown() stops
// accepting, lets the workers finish every queued job, and joins them.
//
// A device error fails the requests it hit (the engine's Error). The worker then probes its
// engine; if the probe fails too (a lost device), the worker leaves service, ready() turns
// false while no worker is left, and the engine is rebuilt (EngineFactory) until it works.
//
// Thread-safety: submit(), depth(), ready(), the heartbeat, engine(), Arrival and Admission may
// be used from any thread.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "engine/engine.h"

namespace camdepth::server {

using Clock = std::chrono::steady_clock;

struct JobResult {
  Prediction prediction;
  double queue_seconds = 0, inference_seconds = 0;
  int batch_size = 0;
  std::string device;
};

struct QueueFull : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct NotAccepting : std::runtime_error {  // shutting down, or not warmed up yet
  using std::runtime_error::runtime_error;
};
struct DeadlineExceeded : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct SchedulerOptions {
  int queue_depth = 64;
  int max_batch = 4;
  std::chrono::milliseconds batch_wait{5};
  int max_in_flight = 4;
  // After this long without a batch and with no request in progress, freed heap memory is
  // handed back to the system (malloc_trim).
  std::chrono::milliseconds idle_trim_after{2000};
};

// Called by a worker after each batch, for metrics: batch size, inference seconds, and the
// queue seconds of each job.
using BatchObserver = std::function<void(int, double, const std::vector<double>&)>;
// Makes a worker's engine anew, after its device failed (a lost device, a reset GPU).
using EngineFactory = std::function<std::unique_ptr<Engine>(size_t worker)>;

class Scheduler {
 public:
  // Without a factory, a worker whose device fails for good stays out of service.
  Scheduler(std::vector<std::unique_ptr<Engine>> engines, SchedulerOptions options,
            BatchObserver observer, EngineFactory rebuild = nullptr);
  ~Scheduler();

  // Runs one inference per engine so that every plan and kernel is built, then accepts jobs.
  void warm_up(int width, int height, const Intrinsics& k);

  // Throws QueueFull or NotAccepting. The image must stay untouched until the future is ready
  // (the job holds a shallow copy). The future throws DeadlineExceeded, or what the engine threw.
  std::future<JobResult> submit(const cv::Mat& rgb, const Intrinsics& k,
                                Clock::time_point deadline);

  // A request being received and decoded, from the handler's start until its submit(): while
  // any is alive, a worker holding a part-filled batch waits (up to batch_wait) for it.
  class Arrival {
   public:
    explicit Arrival(Scheduler& s);
    ~Arrival();
    Arrival(const Arrival&) = delete;
    Arrival& operator=(const Arrival&) = delete;

   private:
    Scheduler& scheduler_;
  };

  // A request from its decoding until its response is built. The constructor waits while
  // max_in_flight others are alive, and throws DeadlineExceeded if the deadline passes first.
  class Admission {
   public:
    Admission(Scheduler& s, Clock::time_point deadline);
    ~Admission();
    Admission(const Admission&) = delete;
    Admission& operator=(const Admission&) = delete;

   private:
    Scheduler& scheduler_;
  };

  void shutdown();  // idempotent
  // Accepting jobs, with at least one worker whose device works; else why not.
  bool ready() const;
  std::string why_not_ready() const;
  int depth() const;
  // The last time every worker was seen alive (idle workers check in every 250 ms).
  Clock::time_point heartbeat() const;
  // The first worker's engine (all serve the same model), and every worker's; a worker's engine
  // may be replaced after a device failure, so callers hold what they are given.
  std::shared_ptr<const Engine> engine() const;
  std::vector<std::shared_ptr<const Engine>> engines() const;

 private:
  struct Job;
  void work(size_t worker);
  std::vector<std::unique_ptr<Job>> take_batch(std::unique_lock<std::mutex>& lock, size_t worker);
  void run_batch(size_t worker, std::vector<std::unique_ptr<Job>> batch);
  void trim_when_idle(std::unique_lock<std::mutex>& lock);
  // After a device error: keeps the worker if its engine still runs, else takes it out of
  // service and rebuilds its engine until that works or the scheduler stops.
  void recover(size_t worker, const std::string& what);

  std::vector<std::shared_ptr<Engine>> engines_;  // replaced under mutex_
  EngineFactory rebuild_;
  std::vector<bool> healthy_;
  SchedulerOptions options_;
  BatchObserver observer_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::unique_ptr<Job>> queue_;
  bool accepting_ = false, stopping_ = false;
  int arriving_ = 0;   // live Arrivals
  int in_flight_ = 0;  // live Admissions
  bool trim_pending_ = false;
  Clock::time_point last_batch_end_;
  std::condition_variable admissible_;
  std::vector<Clock::time_point> beats_;
  std::vector<std::thread> workers_;
};

}  // namespace camdepth::server
