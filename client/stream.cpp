// camdepth-client stream: the frames of a camera, a video file or an image sequence (OpenCV's
// VideoCapture) sent to the server as they come, a bounded number in flight, each answer's
// maps written under DIR/<frame number>/; at the end, frames per second and latency.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <thread>

#include "client/command.h"

namespace camdepth::cli {
namespace {

using Clock = std::chrono::steady_clock;

std::atomic<bool> interrupted{false};
void on_interrupt(int) { interrupted = true; }

struct Frame {
  int64_t number = 0;
  cv::Mat bgr;
  Clock::time_point read_at;
};

// Frames waiting for a sender, at most `capacity` between the reader and the answers: a reader
// that runs ahead of the server waits (a file) or drops frames (a live camera) instead of
// queueing without bound.
class InFlight {
 public:
  explicit InFlight(int capacity) : capacity_(capacity) {}
  // Takes a slot for f: false when none is free and drop is set, or when closed.
  bool push(Frame f, bool drop) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (drop && busy_ >= capacity_) return false;
    room_.wait(lock, [&] { return busy_ < capacity_; });
    ++busy_;
    frames_.push_back(std::move(f));
    ready_.notify_one();
    return true;
  }
  // The next frame, or false once closed and empty.
  bool pop(Frame& f) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait(lock, [&] { return closed_ || !frames_.empty(); });
    if (frames_.empty()) return false;
    f = std::move(frames_.front());
    frames_.pop_front();
    return true;
  }
  void done() {
    std::lock_guard<std::mutex> lock(mutex_);
    --busy_;
    room_.notify_one();
  }
  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    ready_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable room_, ready_;
  std::deque<Frame> frames_;
  int capacity_, busy_ = 0;  // frames queued or being sent
  bool closed_ = false;
};

struct Tally {
  std::mutex mutex;
  std::vector<double> latency_ms;  // read to answer written, of each answered frame
  int64_t read = 0, dropped = 0, failed = 0;
  int worst = 0;  // the exit code
  void failure(int code, const std::string& line) {
    std::lock_guard<std::mutex> lock(mutex);
    ++failed;
    worst = std::max(worst, code);
    std::fprintf(stderr, "%s%s\n", isatty(fileno(stderr)) ? "\r\033[K" : "", line.c_str());
  }
};

bool is_camera_index(const std::string& source) {
  return !source.empty() && source.size() < 4 &&
         std::all_of(source.begin(), source.end(), [](char c) { return std::isdigit(c); });
}

cv::VideoCapture open_source(const std::string& source) {
  const bool sequence = source.find('%') != std::string::npos;
  if (!is_camera_index(source) && !sequence && !std::filesystem::exists(source))
    throw UsageError(source + ": no such camera or file");
  // Each backend OpenCV tries logs why it cannot open the source; the one message is ours.
  const auto level = cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  cv::VideoCapture capture;
  if (is_camera_index(source))
    capture.open(std::stoi(source));
  else
    capture.open(source);
  cv::utils::logging::setLogLevel(level);
  if (!capture.isOpened())
    throw UsageError(source +
                     ": cannot open it (a camera index or device such as /dev/video0, a video "
                     "file, or an image sequence such as frames/%04d.png)");
  return capture;
}

std::string frame_name(int64_t number) {
  char name[32];
  std::snprintf(name, sizeof name, "%06lld", static_cast<long long>(number));
  return name;
}

struct StreamSettings {
  CalibratedCamera camera;
  PredictOptions options;
  std::string encoding;       // .png or .jpg
  std::filesystem::path out;  // "" writes nothing
};

// One sender: encodes each frame, sends it, writes the answer.
void send_frames(Client& client, InFlight& frames, const StreamSettings& s, Tally& tally) {
  for (Frame f; frames.pop(f); frames.done()) {
    const std::string name = frame_name(f.number);
    std::vector<uchar> encoded;
    if (!cv::imencode(s.encoding, f.bgr, encoded)) {
      tally.failure(kBadInput, "frame " + name + ": cannot encode it");
      continue;
    }
    CameraIntrinsics k;
    try {
      k = intrinsics_for(s.camera, f.bgr.cols, f.bgr.rows);
    } catch (const std::runtime_error& e) {
      tally.failure(kBadInput, "frame " + name + ": " + e.what());
      continue;
    }
    PredictOptions options = s.options;
    options.request_id = "frame-" + name;
    PredictResult r;
    const Status status =
        client.predict_file(std::string(encoded.begin(), encoded.end()), k, options, &r);
    if (!status.ok()) {
      tally.failure(status_exit(status), "frame " + name + ": " + status.message());
      continue;
    }
    if (!s.out.empty() && !write_outputs(r, s.out / name)) {
      tally.failure(kWriteError, "frame " + name + ": cannot write under " + s.out.string());
      continue;
    }
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - f.read_at).count();
    std::lock_guard<std::mutex> lock(tally.mutex);
    tally.latency_ms.push_back(ms);
  }
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))];
}

void report(const std::string& source, const Tally& t, double seconds) {
  const auto answered = static_cast<double>(t.latency_ms.size());
  std::ostringstream line;
  line.setf(std::ios::fixed);
  line.precision(1);
  line << "streamed " << source << ": " << t.read << " frames read, " << t.latency_ms.size()
       << " answered, " << t.failed << " failed, " << t.dropped << " dropped; "
       << answered / std::max(seconds, 1e-9) << " frames/s; latency p50 "
       << percentile(t.latency_ms, 0.5) << " ms, p95 " << percentile(t.latency_ms, 0.95)
       << " ms, max " << percentile(t.latency_ms, 1.0) << " ms\n";
  std::cout << line.str();
}

int stream(const Args& a) {
  const std::string source = a.positional.at(0);
  StreamSettings s;
  s.camera = camera(a);
  s.options = predict_options(a);
  s.encoding = "." + a.get("encoding", "png");
  s.out = a.get("out");
  const int in_flight = a.has("in-flight") ? a.integer("in-flight", 1, 64) : 2;
  const int64_t max_frames = a.has("max-frames") ? a.integer("max-frames", 1, 1 << 30) : -1;
  // A live camera does not wait for the server: its next frame is newer than a queued one.
  const bool drop = a.flag("drop") || is_camera_index(source) || source.rfind("/dev/", 0) == 0;
  cv::VideoCapture capture = open_source(source);
  const auto client = connect(a);

  InFlight frames(in_flight);
  Tally tally;
  std::vector<std::thread> senders;
  for (int i = 0; i < in_flight; ++i)
    senders.emplace_back([&] { send_frames(*client, frames, s, tally); });
  interrupted = false;
  const auto previous = std::signal(SIGINT, on_interrupt);  // Ctrl-C: finish what is in flight
  const auto start = Clock::now();
  for (int64_t number = 0; !interrupted && (max_frames < 0 || number < max_frames); ++number) {
    Frame f;
    if (!capture.read(f.bgr) || f.bgr.empty()) break;
    f.number = number;
    f.read_at = Clock::now();
    {
      std::lock_guard<std::mutex> lock(tally.mutex);
      ++tally.read;
    }
    if (!frames.push(std::move(f), drop)) {
      std::lock_guard<std::mutex> lock(tally.mutex);
      ++tally.dropped;
    }
  }
  frames.close();
  for (std::thread& t : senders) t.join();
  std::signal(SIGINT, previous);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (tally.read == 0) throw UsageError(source + ": no frame could be read");
  report(source, tally, seconds);
  return tally.worst;
}

}  // namespace

Command stream_command() {
  std::vector<Option> options = request_options();
  const std::vector<Option> rest = {
      {"out", "DIR", "write each frame's maps under DIR/<frame number>/ (nothing written without)"},
      {"encoding",
       "FORMAT",
       "how frames are sent: lossless png, or jpg, smaller (png)",
       false,
       false,
       {"png", "jpg"}},
      {"in-flight", "N", "frames sent and not yet answered at most, 1..64 (2)"},
      {"max-frames", "N", "stop after N frames (a camera streams until Ctrl-C)"},
      {"drop", "",
       "drop a frame when N are in flight instead of waiting (the default for a camera)"}};
  options.insert(options.end(), rest.begin(), rest.end());
  for (const Option& o : connection_options(true)) options.push_back(o);
  return {"stream",
          "send the frames of a camera, a video or an image sequence as they come",
          "SOURCE is a camera (its index, such as 0, or its device, such as /dev/video0), a video "
          "file, or an image sequence (frames/%04d.png). A camera's frames are dropped while N "
          "are in flight, so that what is sent stays current; a file's wait. Ctrl-C stops "
          "reading and lets the frames in flight finish. At the end: frames read, answered, "
          "failed and dropped, frames per second, and the latency from reading a frame to "
          "having its answer (p50, p95, max).",
          {{"SOURCE", "the camera, video file or image sequence"}},
          options,
          stream};
}

}  // namespace camdepth::cli
