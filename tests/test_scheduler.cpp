// The daemon's queue on its own, with a real engine: batching of equal network sizes, a bad
// job in a batch failing alone, deadlines passing in the queue, a full queue, the bound on
// requests in flight, and shutdown finishing what was queued.
#include <gtest/gtest.h>
#include <malloc.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <thread>

#include "engine/error.h"
#include "server/scheduler.h"

namespace camdepth::server {
namespace {

const std::string kModel = CAMDEPTH_SHIPPED_MODEL;

std::unique_ptr<Scheduler> make(int queue_depth, int max_batch, int wait_ms, int max_in_flight = 4,
                                int idle_trim_ms = 2000, BatchObserver observer = nullptr) {
  std::vector<std::unique_ptr<Engine>> engines;
  EngineOptions o;
  o.cache_dir = CAMDEPTH_KERNEL_CACHE;
  engines.push_back(Engine::create(kModel, o));
  auto s = std::make_unique<Scheduler>(
      std::move(engines),
      SchedulerOptions{queue_depth, max_batch, std::chrono::milliseconds(wait_ms), max_in_flight,
                       std::chrono::milliseconds(idle_trim_ms)},
      std::move(observer));
  s->warm_up(64, 48, {50, 50, 32, 24});
  return s;
}

cv::Mat image(int w, int h, int value) { return cv::Mat(h, w, CV_8UC3, cv::Scalar::all(value)); }

Clock::time_point in_seconds(double s) {
  return Clock::now() +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

TEST(Scheduler, BatchesEqualSizesAndABadJobFailsAlone) {
  auto s = make(16, 4, 200);
  const cv::Mat a = image(96, 64, 40), b = image(96, 64, 200);
  auto good1 = s->submit(a, {80, 80, 48, 32}, in_seconds(60));
  EXPECT_THROW(s->submit(b, {-1, -1, 48, 32}, in_seconds(60)), Error);
  // The handler would never queue a grey image; the engine refuses it inside the batch.
  auto bad = s->submit(cv::Mat(64, 96, CV_8UC1, cv::Scalar(7)), {80, 80, 48, 32}, in_seconds(60));
  auto good2 = s->submit(b, {120, 120, 40, 30}, in_seconds(60));
  const JobResult r1 = good1.get(), r2 = good2.get();
  EXPECT_EQ(r1.prediction.inverse_depth.size(), cv::Size(96, 64));
  EXPECT_EQ(r2.prediction.geometry.image_intrinsics.fx, 120);
  try {
    bad.get();
    ADD_FAILURE() << "the bad job succeeded";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
  }
  // Alone, each answer equals what the engine gives for that image alone.
  const Prediction alone = s->engine()->predict(b, {120, 120, 40, 30});
  cv::Mat d;
  cv::absdiff(alone.inverse_depth, r2.prediction.inverse_depth, d);
  EXPECT_LT(cv::norm(d, cv::NORM_INF), 1e-4);
}

TEST(Scheduler, SameSizeJobsShareABatch) {
  // The waits leave room for a cold kernel cache under the sanitizers (PoCL compiles each new
  // work-group size at its first launch) and stay below the batch wait they must not sit out.
  auto s = make(16, 4, 60000);
  std::vector<std::future<JobResult>> f;
  {
    const Scheduler::Arrival more(*s);  // as the HTTP handler of a request still arriving
    for (int i = 0; i < 3; ++i)
      f.push_back(s->submit(image(96, 64, 50 * i), {80, 80, 48, 32}, in_seconds(120)));
  }  // the batch closes here, not after 60 s
  for (auto& x : f) {
    ASSERT_EQ(x.wait_for(std::chrono::seconds(40)), std::future_status::ready);
    EXPECT_EQ(x.get().batch_size, 3);
  }
}

TEST(Scheduler, MixedValidSizesAreReportedAsTheyRan) {
  // Requests that pad to the same network size share a scheduler batch, but the engine runs
  // each valid size as its own pass: the answers and the metrics must say so.
  std::mutex m;
  std::vector<int> observed;
  auto s = make(16, 4, 60000, 4, 2000, [&](int n, double, const std::vector<double>& waits) {
    std::lock_guard<std::mutex> lock(m);
    observed.push_back(n);
    EXPECT_EQ(static_cast<int>(waits.size()), n);
  });
  const Intrinsics k{80, 80, 48, 32};
  const Geometry big = s->engine()->geometry_for(96, 64, k);
  int other_height = 0;
  for (int h = 63; h > 32 && !other_height; --h) {
    const Geometry g = s->engine()->geometry_for(96, h, k);
    if (g.padded_height == big.padded_height && g.padded_width == big.padded_width &&
        g.valid_height != big.valid_height)
      other_height = h;
  }
  ASSERT_GT(other_height, 0) << "no smaller image pads to the same network size";
  std::vector<std::future<JobResult>> f;
  {
    const Scheduler::Arrival more(*s);
    f.push_back(s->submit(image(96, 64, 60), k, in_seconds(120)));
    f.push_back(s->submit(image(96, other_height, 90), k, in_seconds(120)));
    f.push_back(s->submit(image(96, 64, 120), k, in_seconds(120)));
  }
  std::vector<int> sizes;
  for (auto& x : f) {
    ASSERT_EQ(x.wait_for(std::chrono::seconds(40)), std::future_status::ready);
    const JobResult r = x.get();
    sizes.push_back(r.batch_size);
    EXPECT_EQ(r.batch_size, r.prediction.batch_size);
    EXPECT_GT(r.inference_seconds, 0);
  }
  EXPECT_EQ(sizes, (std::vector<int>{2, 1, 2}));
  std::lock_guard<std::mutex> lock(m);
  std::sort(observed.begin(), observed.end());
  EXPECT_EQ(observed, (std::vector<int>{1, 2}));
}

TEST(Scheduler, ALoneRequestDoesNotWaitForABatch) {
  auto s = make(16, 4, 120000);
  auto f = s->submit(image(96, 64, 80), {80, 80, 48, 32}, in_seconds(240));
  // Nothing else is arriving, so the worker must not sit out the 120 s batch wait.
  ASSERT_EQ(f.wait_for(std::chrono::seconds(60)), std::future_status::ready);
  EXPECT_EQ(f.get().batch_size, 1);
}

TEST(Scheduler, FullQueueDeadlinesAndShutdown) {
  auto s = make(2, 1, 0);
  const cv::Mat big = image(640, 480, 90);
  auto running = s->submit(big, {500, 500, 320, 240}, in_seconds(60));
  std::vector<std::future<JobResult>> queued;
  bool refused = false;
  for (int i = 0; i < 8 && !refused; ++i) {
    try {
      queued.push_back(s->submit(big, {500, 500, 320, 240}, in_seconds(60)));
    } catch (const QueueFull&) {
      refused = true;
    }
  }
  EXPECT_TRUE(refused);
  for (auto& q : queued) q.get();
  running.get();
  auto late = s->submit(big, {500, 500, 320, 240}, Clock::now());  // already past
  EXPECT_THROW(late.get(), DeadlineExceeded);

  auto last = s->submit(big, {500, 500, 320, 240}, in_seconds(60));
  s->shutdown();  // finishes what is queued
  EXPECT_EQ(last.get().prediction.inverse_depth.cols, 640);
  EXPECT_THROW(s->submit(big, {500, 500, 320, 240}, in_seconds(60)), NotAccepting);
  EXPECT_FALSE(s->ready());
}

TEST(Scheduler, AdmissionBoundsTheRequestsInFlight) {
  auto s = make(16, 1, 0, 2);
  std::optional<Scheduler::Admission> first;
  first.emplace(*s, in_seconds(60));
  const Scheduler::Admission second(*s, in_seconds(60));
  EXPECT_THROW(Scheduler::Admission(*s, in_seconds(0.2)), DeadlineExceeded);
  // A third waits for a place, and gets the one the first gives back.
  std::promise<void> admitted;
  std::thread third([&] {
    const Scheduler::Admission a(*s, in_seconds(120));
    admitted.set_value();
  });
  std::future<void> in = admitted.get_future();
  EXPECT_EQ(in.wait_for(std::chrono::milliseconds(300)), std::future_status::timeout);
  first.reset();
  EXPECT_EQ(in.wait_for(std::chrono::seconds(60)), std::future_status::ready);
  third.join();
  // Stopping lets waiting requests through, for submit() to answer NotAccepting.
  const Scheduler::Admission again(*s, in_seconds(60));
  s->shutdown();
  const Scheduler::Admission after(*s, in_seconds(60));
  EXPECT_THROW(s->submit(image(64, 48, 1), {50, 50, 32, 24}, in_seconds(60)), NotAccepting);
}

// GCC names the sanitizer in a macro, clang answers __has_feature (which GCC 12 lacks, so the
// two cannot share one #if).
#if defined(__has_feature)
#define CAMDEPTH_HAS_FEATURE(name) __has_feature(name)
#else
#define CAMDEPTH_HAS_FEATURE(name) 0
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__) || \
    CAMDEPTH_HAS_FEATURE(address_sanitizer) || CAMDEPTH_HAS_FEATURE(thread_sanitizer)
#define CAMDEPTH_SANITIZER_HEAP 1
#endif

TEST(Scheduler, AnIdleServiceHandsFreedHeapBack) {
#ifdef CAMDEPTH_SANITIZER_HEAP
  GTEST_SKIP() << "the sanitizer's allocator keeps its own heap";
#else
  mallopt(M_MMAP_THRESHOLD, 64 << 20);  // as camdepthd: big blocks come from the heap
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  auto s = make(16, 1, 0, 4, 100);
  // A freed 32 MB block at the top of the heap stays there, releasable.
  char* volatile block = static_cast<char*>(std::malloc(32 << 20));
  block[0] = 1;
  std::free(block);
  ASSERT_GE(mallinfo2().keepcost, size_t(32) << 20);
  s->submit(image(64, 48, 1), {50, 50, 32, 24}, in_seconds(60)).get();
  for (int i = 0; i < 200 && mallinfo2().keepcost >= (size_t(32) << 20); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_LT(mallinfo2().keepcost, size_t(32) << 20);
#endif
}

}  // namespace
}  // namespace camdepth::server
