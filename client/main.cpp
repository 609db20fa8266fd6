// camdepth-client: the command-line client of camdepthd.
// Exit codes: 0 every image done; 1 the server refused or failed at least one image;
// 2 usage or invalid local input (arguments, camera info, unreadable image);
// 3 no connection to the server; 4 an output could not be written.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "cli/command_line.h"
#include "client/camera_info.h"
#include "client/client.h"
#include "client/command.h"
#include "io/image_header.h"

namespace camdepth::cli {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read the image");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class Progress {
 public:
  explicit Progress(size_t total) : total_(total), tty_(isatty(fileno(stderr))) {}
  void done(const std::string& line) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++done_;
    if (!line.empty()) std::fprintf(stderr, "%s%s\n", tty_ ? "\r\033[K" : "", line.c_str());
    if (!tty_) return;
    const int width = 30, filled = static_cast<int>(width * done_ / std::max<size_t>(total_, 1));
    std::fprintf(stderr, "\r[%s%s] %zu/%zu", std::string(filled, '#').c_str(),
                 std::string(width - filled, ' ').c_str(), done_, total_);
    if (done_ == total_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  std::mutex mutex_;
  size_t total_, done_ = 0;
  bool tty_;
};

struct Outcome {
  int code = 0;
  std::string line;  // what went wrong, or "" when it went right
};

// One image: read, its intrinsics checked against the calibration, sent, its outputs written.
// Runs on the worker threads, so it answers every failure instead of throwing.
Outcome predict_one(Client& client, const std::string& path, const CalibratedCamera& cam,
                    PredictOptions options, const std::filesystem::path& out) {
  std::string bytes;
  CameraIntrinsics k;
  try {
    bytes = read_file(path);
    const cv::Size size = io::declared_size(bytes);
    k = intrinsics_for(cam, size.width, size.height);
  } catch (const std::runtime_error& e) {
    return {kBadInput, path + ": " + e.what()};
  }
  options.request_id = std::filesystem::path(path).filename().string();
  PredictResult r;
  const Status s = client.predict_file(bytes, k, options, &r);
  if (!s.ok()) return {status_exit(s), path + ": " + s.message()};
  if (!write_outputs(r, out / std::filesystem::path(path).stem()))
    return {kWriteError, path + ": cannot write the outputs under " + out.string()};
  return {};
}

int predict(const Args& a) {
  const CalibratedCamera cam = camera(a);
  const std::filesystem::path out = a.need("out");
  const PredictOptions options = predict_options(a);
  const int concurrency = a.has("concurrency") ? a.integer("concurrency", 1, 256) : 4;
  // Two images with one name would write into one folder: refuse before sending anything.
  std::set<std::string> stems;
  for (const std::string& path : a.positional) {
    if (!std::filesystem::is_regular_file(path)) throw UsageError(path + ": no such file");
    if (!stems.insert(std::filesystem::path(path).stem().string()).second)
      throw UsageError("two images are named " + std::filesystem::path(path).stem().string() +
                       "; their outputs would share a folder");
  }
  const auto client = connect(a);

  std::atomic<size_t> next{0};
  std::atomic<int> worst{0};
  Progress progress(a.positional.size());
  auto work = [&] {
    for (size_t i = next++; i < a.positional.size(); i = next++) {
      const Outcome o = predict_one(*client, a.positional[i], cam, options, out);
      int seen = worst.load();
      while (o.code > seen && !worst.compare_exchange_weak(seen, o.code)) {
      }
      progress.done(o.line);
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < std::min<int>(concurrency, static_cast<int>(a.positional.size())); ++t)
    threads.emplace_back(work);
  for (std::thread& t : threads) t.join();
  if (worst == 0)
    std::cout << "wrote the outputs of " << a.positional.size() << " image"
              << (a.positional.size() == 1 ? "" : "s") << " under " << out.string() << "\n";
  return worst;
}

int health(const Args& a) {
  Health h;
  const Status s = connect(a)->health(&h);
  if (!s.ok()) {
    std::cerr << "camdepth-client: " << s.message() << "\n";
    return status_exit(s);
  }
  std::cout << "live: " << (h.live ? "yes" : "no") << "\nready: " << (h.ready ? "yes" : "no")
            << "\n";
  return h.ready ? 0 : kServerError;
}

int model(const Args& a) {
  std::string text;
  const Status s = connect(a)->model(&text);
  if (!s.ok()) {
    std::cerr << "camdepth-client: " << s.message() << "\n";
    return status_exit(s);
  }
  std::cout << text << "\n";
  return 0;
}

Command predict_command() {
  std::vector<Option> options = request_options();
  options.push_back({"out", "DIR", "where the outputs go", true});
  options.push_back({"concurrency", "N", "images in flight at once, 1..256 (4)"});
  for (const Option& o : connection_options(true)) options.push_back(o);
  return {"predict",
          "send images to the server, write what it answers",
          "The outputs of IMAGE go to DIR/<IMAGE's name without extension>/<output>.<exr|png|ply>, "
          "as the server sent them.",
          {{"IMAGE", "the images", true}},
          options,
          predict};
}

Program client_program() {
  return {{"camdepth-client",
           "the command-line client of the camdepthd depth service",
           "",
           {},
           {},
           {},
           {predict_command(),
            {"health",
             "whether the server is live and ready",
             "",
             {},
             connection_options(false),
             health},
            {"model", "the server's model, as JSON", "", {}, connection_options(true), model},
            stream_command()}},
          "0  ok\n1  the server refused or failed at least one image\n2  usage or invalid local "
          "input (arguments, camera info, unreadable image)\n3  no connection to the server\n4  an "
          "output could not be written",
          1};
}

}  // namespace
}  // namespace camdepth::cli

int main(int argc, char** argv) {
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);  // before OpenCV's first image call
  try {
    return camdepth::cli::run_program(camdepth::cli::client_program(), argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "camdepth-client: " << e.what() << "\n";
    return camdepth::cli::kServerError;
  }
}
