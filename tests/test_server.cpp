// camdepthd through the client library, against the engine in-process: the real daemon on a
// free port with the shipped model; every output, format and input encoding; 32 concurrent
// clients with different images and intrinsics; errors as Status.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "client/client.h"
#include "engine/engine.h"
#include "io/images.h"

namespace camdepth {
namespace {

const std::string kModel = CAMDEPTH_SHIPPED_MODEL;
const std::string kCache = CAMDEPTH_KERNEL_CACHE;

// camdepthd as a child process; its log goes to a file.
class DaemonProcess {
 public:
  explicit DaemonProcess(std::vector<std::string> flags) {
    static int started = 0;
    log_ = std::string(CAMDEPTH_WORK_DIR) + "/camdepthd-" + std::to_string(getpid()) + "-" +
           std::to_string(started++) + ".log";
    std::vector<std::string> args = {CAMDEPTHD, "--listen",    "127.0.0.1:0", "--model",
                                     kModel,    "--cache-dir", kCache};
    args.insert(args.end(), flags.begin(), flags.end());
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 2);
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    const std::string listening = "listening on http://127.0.0.1:";
    for (int i = 0; i < 6000 && url_.empty(); ++i) {
      const std::string text = log();
      const size_t at = text.find(listening);
      const size_t end = at == std::string::npos ? at : text.find('\n', at);
      if (end != std::string::npos)
        url_ =
            "http://127.0.0.1:" + text.substr(at + listening.size(), end - at - listening.size());
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  ~DaemonProcess() { stop(); }
  int stop() {
    if (pid_ <= 0) return status_;
    kill(pid_, SIGTERM);
    int st = 0;
    waitpid(pid_, &st, 0);
    pid_ = 0;
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    return status_;
  }
  std::string log() const {
    std::ifstream in(log_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  const std::string& url() const { return url_; }

 private:
  std::string log_, url_;
  pid_t pid_ = 0;
  int status_ = -1;
};

class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // A long deadline: under the sanitizers 32 requests take longer than the default 30 s.
    daemon_ = new DaemonProcess({"--queue-depth", "64", "--deadline-ms", "900000"});
    ASSERT_FALSE(daemon_->url().empty()) << daemon_->log();
    ClientOptions o;
    o.url = daemon_->url();
    ASSERT_TRUE(Client::Create(o, &client_).ok());
    for (int i = 0; i < 3000; ++i) {  // kernels may be built from scratch
      Health h;
      if (client_->health(&h).ok() && h.ready) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    EngineOptions eo;
    eo.cache_dir = kCache;
    engine_ = Engine::create(kModel, eo).release();
  }
  static void TearDownTestSuite() {
    EXPECT_EQ(daemon_->stop(), 0) << daemon_->log();
    delete daemon_;
    delete engine_;
    client_.reset();
  }
  static DaemonProcess* daemon_;
  static std::unique_ptr<Client> client_;
  static Engine* engine_;
};
DaemonProcess* ServerTest::daemon_ = nullptr;
std::unique_ptr<Client> ServerTest::client_;
Engine* ServerTest::engine_ = nullptr;

cv::Mat random_rgb(int w, int h, uint32_t seed) {
  // Smooth blobs plus noise: something a depth network reacts to.
  std::mt19937 rng(seed);
  cv::Mat small(4 + rng() % 6, 4 + rng() % 6, CV_8UC3);
  cv::randu(small, 0, 255);
  cv::Mat m, noise(h, w, CV_8UC3);
  cv::resize(small, m, {w, h}, 0, 0, cv::INTER_CUBIC);
  cv::theRNG().state = seed;
  cv::randn(noise, 0, 12);
  return m + noise;
}

std::string encode(const cv::Mat& m, const std::string& ext) {
  std::vector<uchar> buf;
  EXPECT_TRUE(cv::imencode(ext, m, buf));
  return std::string(buf.begin(), buf.end());
}

double max_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  EXPECT_EQ(a.size(), b.size());
  EXPECT_EQ(a.type(), b.type());
  if (a.size() != b.size() || a.type() != b.type()) return 1e9;
  cv::Mat d;
  cv::absdiff(a, b, d);
  d.setTo(0, d != d);  // inf - inf
  double mx = 0;
  cv::minMaxLoc(d.reshape(1), nullptr, &mx);
  return mx;
}

cv::Mat depth_of(const cv::Mat& inverse_depth) {
  cv::Mat d;
  cv::divide(1.0, inverse_depth, d, CV_32F);
  return d;
}

void expect_same_maps(const PredictResult& r, const Prediction& p, bool png, double tol) {
  ASSERT_EQ(r.outputs.count("inverse_depth"), 1u);
  const double id_step = png ? 0.5 / 1000 : 0, conf_step = png ? 0.5 / 65535 : 0;
  EXPECT_LE(max_abs_diff(r.outputs.at("inverse_depth").values, p.inverse_depth), id_step + tol);
  EXPECT_LE(max_abs_diff(r.outputs.at("confidence").values, p.confidence), conf_step + tol);
  EXPECT_LE(max_abs_diff(r.outputs.at("normals").values, p.normals), conf_step * 2 + tol);
  if (r.outputs.count("depth")) {
    cv::Mat expected = depth_of(p.inverse_depth), got = r.outputs.at("depth").values;
    // Depth is compared where both are finite and below PNG's 65.535 m ceiling.
    const cv::Mat valid = (expected < 60) & (got < 60);
    cv::Mat d;
    cv::absdiff(expected, got, d);
    double mx = 0;
    cv::minMaxLoc(d, nullptr, &mx, nullptr, nullptr, valid);
    EXPECT_LE(mx, (png ? 0.5 / 1000 : 0) + tol * 100);
  }
}

TEST_F(ServerTest, EveryInputEncodingOutputAndFormatMatchesTheEngine) {
  const cv::Mat rgb = random_rgb(333, 251, 5);
  cv::Mat bgr, grey, bgr16, bgr_f;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  bgr.convertTo(bgr16, CV_16U, 257);
  bgr.convertTo(bgr_f, CV_32F, 1 / 255.0);
  const std::vector<std::pair<std::string, std::string>> inputs = {
      {"png", encode(bgr, ".png")},   {"png16", encode(bgr16, ".png")},
      {"jpeg", encode(bgr, ".jpg")},  {"tiff", encode(bgr, ".tiff")},
      {"exr", encode(bgr_f, ".exr")}, {"grey png", encode(grey, ".png")}};
  const CameraIntrinsics k{290, 280, 170.5, 121.25};
  for (const auto& [name, bytes] : inputs)
    for (const std::string format : {"exr", "png"}) {
      SCOPED_TRACE(name + " -> " + format);
      PredictOptions o;
      o.format = format;
      o.outputs = {"inverse_depth", "depth", "confidence", "normals", "points", "preview"};
      PredictResult r;
      const Status s = client_->predict_file(bytes, k, o, &r);
      ASSERT_TRUE(s.ok()) << s.message();
      const cv::Mat decoded = io::decode_rgb(bytes);
      const Prediction p = engine_->predict(decoded, {k.fx, k.fy, k.cx, k.cy});
      expect_same_maps(r, p, format == "png", 1e-4);
      EXPECT_EQ(r.outputs.at("preview").values.size(), cv::Size(333, 251));
      EXPECT_EQ(r.outputs.at("preview").values.type(), CV_8UC3);
      EXPECT_GT(r.outputs.at("points").bytes.size(), 333u * 251u);
      EXPECT_NEAR(r.network_intrinsics.fx, p.geometry.network_intrinsics.fx, 1e-9);
      EXPECT_NEAR(r.network_intrinsics.cy, p.geometry.network_intrinsics.cy, 1e-9);
    }
}

TEST_F(ServerTest, ThirtyTwoConcurrentClientsGetTheirOwnAnswers) {
  constexpr int kClients = 32;
  struct Case {
    cv::Mat rgb;
    CameraIntrinsics k;
    PredictResult result;
    Status status;
  };
  std::vector<Case> cases(kClients);
  std::mt19937 rng(2024);
  for (int i = 0; i < kClients; ++i) {
    // Few sizes, so that some requests share a network size and are batched together.
    const int w = 160 + 64 * (i % 4) + (i % 3), h = 120 + 48 * (i % 3) + (i % 5);
    cases[i].rgb = random_rgb(w, h, 100 + i);
    const double f = std::uniform_real_distribution<double>(0.6, 1.4)(rng) * w;
    cases[i].k = {f, f * std::uniform_real_distribution<double>(0.95, 1.05)(rng),
                  w * std::uniform_real_distribution<double>(0.4, 0.6)(rng),
                  h * std::uniform_real_distribution<double>(0.4, 0.6)(rng)};
  }
  std::vector<std::thread> threads;
  for (int i = 0; i < kClients; ++i)
    threads.emplace_back([&, i] {
      PredictOptions o;
      o.request_id = "client-" + std::to_string(i);
      cases[i].status = client_->predict(cases[i].rgb, cases[i].k, o, &cases[i].result);
    });
  for (std::thread& t : threads) t.join();
  int batched = 0;
  for (int i = 0; i < kClients; ++i) {
    SCOPED_TRACE("client " + std::to_string(i));
    ASSERT_TRUE(cases[i].status.ok()) << cases[i].status.message();
    EXPECT_EQ(cases[i].result.request_id, "client-" + std::to_string(i));
    const CameraIntrinsics& k = cases[i].k;
    const Prediction p = engine_->predict(cases[i].rgb, {k.fx, k.fy, k.cx, k.cy});
    expect_same_maps(cases[i].result, p, false, 1e-4);
    batched += cases[i].result.batch_size > 1;
  }
  std::cout << batched << " of " << kClients << " requests ran in batches of 2 or more\n";
}

TEST_F(ServerTest, ErrorsComeBackAsStatusWithTheProblemDetail) {
  PredictResult r;
  Status s = client_->predict(random_rgb(64, 48, 1), {-1, -1, 32, 24}, {}, &r);
  EXPECT_EQ(s.http_status, 422);
  EXPECT_EQ(s.type, "urn:camdepth:problem:invalid-intrinsics");
  EXPECT_NE(s.detail.find("focal"), std::string::npos) << s.detail;
  PredictOptions o;
  o.outputs = {"height"};
  s = client_->predict(random_rgb(64, 48, 1), {50, 50, 32, 24}, o, &r);
  EXPECT_EQ(s.http_status, 400);
  s = client_->predict_file("definitely not an image", {50, 50, 32, 24}, {}, &r);
  EXPECT_EQ(s.http_status, 400);
  EXPECT_EQ(s.type, "urn:camdepth:problem:undecodable-image");
  std::string model;
  ASSERT_TRUE(client_->model(&model).ok());
  EXPECT_NE(model.find(CAMDEPTH_SHIPPED_MODEL_ID), std::string::npos);
}

TEST(Client, RetriesA503UntilTheQueueHasRoom) {
  DaemonProcess daemon({"--queue-depth", "1", "--max-batch", "1"});
  ASSERT_FALSE(daemon.url().empty()) << daemon.log();
  auto statuses = [&](int retries) {
    ClientOptions o;
    o.url = daemon.url();
    o.retries = retries;
    o.backoff_s = 0.05;
    std::unique_ptr<Client> c;
    EXPECT_TRUE(Client::Create(o, &c).ok());
    Health h;
    for (int i = 0; i < 3000 && !(c->health(&h).ok() && h.ready); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::vector<int> out(12);
    std::vector<std::thread> threads;
    for (int i = 0; i < 12; ++i)
      threads.emplace_back([&, i] {
        PredictResult r;
        out[i] = c->predict(random_rgb(320, 240, i), {300, 300, 160, 120}, {}, &r).http_status;
      });
    for (std::thread& t : threads) t.join();
    return out;
  };
  const std::vector<int> without = statuses(0), with = statuses(20);
  EXPECT_NE(std::count(without.begin(), without.end(), 503), 0);
  EXPECT_EQ(std::count(with.begin(), with.end(), 200), 12);
  EXPECT_EQ(daemon.stop(), 0) << daemon.log();
}

// What a daemon killed while writing an answer leaves: the headers and part of the body.
TEST(Client, RetriesAnAnswerCutOffBeforeItsEnd) {
  const std::string body = "{\"model\": \"" + std::string(4000, 'm') + "\"}";
  std::atomic<int> answers{0}, cuts_left{0};
  httplib::Server server;
  server.Get("/v1/model", [&](const httplib::Request&, httplib::Response& res) {
    ++answers;
    const bool cut = cuts_left-- > 0;
    res.set_content_provider(
        body.size(), "application/json", [&, cut](size_t offset, size_t, httplib::DataSink& sink) {
          if (cut) {
            sink.write(body.data(), body.size() / 2);
            return false;  // httplib closes the connection with the answer half sent
          }
          sink.write(body.data() + offset, body.size() - offset);
          return true;
        });
  });
  const int port = server.bind_to_any_port("127.0.0.1");
  ASSERT_GT(port, 0);
  std::thread serving([&] { server.listen_after_bind(); });
  auto fetch = [&](int retries, int cuts, std::string* text) {
    cuts_left = cuts;
    answers = 0;
    ClientOptions o;
    o.url = "http://127.0.0.1:" + std::to_string(port);
    o.retries = retries;
    o.backoff_s = 0.01;
    std::unique_ptr<Client> c;
    EXPECT_TRUE(Client::Create(o, &c).ok());
    return c->model(text);
  };
  std::string text;
  Status s = fetch(0, 1, &text);
  EXPECT_EQ(s.http_status, 0) << s.message();
  EXPECT_EQ(answers, 1);
  EXPECT_TRUE(text.empty());
  s = fetch(2, 2, &text);
  EXPECT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(answers, 3);
  EXPECT_EQ(text, body);
  s = fetch(2, 3, &text);  // out of retries: the cut answer is an error, never half a body
  EXPECT_EQ(s.http_status, 0);
  EXPECT_EQ(answers, 3);
  server.stop();
  serving.join();
}

TEST(Client, NoServerIsATransportFailureAndABadUrlIsRefused) {
  std::unique_ptr<Client> c;
  ClientOptions o;
  for (const char* bad : {"ftp://example", "http://host:99999", "http://host/path", "a b", ""}) {
    o.url = bad;
    EXPECT_FALSE(Client::Create(o, &c).ok()) << bad;
  }
  for (const char* good : {"https://127.0.0.1", "https://[::1]:8443/", "127.0.0.1:8080"}) {
    o.url = good;
    EXPECT_TRUE(Client::Create(o, &c).ok()) << good;
  }
  o.url = "http://127.0.0.1:1";  // nothing listens on port 1
  o.retries = 1;
  o.backoff_s = 0.01;
  ASSERT_TRUE(Client::Create(o, &c).ok());
  Health h;
  const Status s = c->health(&h);
  EXPECT_EQ(s.http_status, 0);
  EXPECT_FALSE(s.ok());
}

}  // namespace
}  // namespace camdepth
