// Raw bytes to camdepthd's HTTP layer on loopback: request line and headers, framing
// (Content-Length, chunked), multipart/form-data and JSON bodies, then the predict input
// checks. Every answer must be a client error or a success: a 5xx means the daemon took the
// client's bytes for its own failure.
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <thread>

#include "server/http.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/fuzz/predict_input.h"

namespace {

using namespace camdepth;

struct LoopbackServer {
  std::unique_ptr<server::HttpServer> http;
  std::thread serving;
  int port = 0;
};

// Never destroyed: libFuzzer ends the process while connection threads may still be closing.
LoopbackServer& loopback() {
  static LoopbackServer* s = new LoopbackServer;
  return *s;
}

std::vector<server::Route> routes() {
  return {{"POST", "/v1/predict", "predict",
           [](const server::HttpRequest& r, server::HttpResponse& res) {
             fuzz::read_predict_input(r);
             res.body = "{}";
           }},
          {"GET", "/v1/health/live", "live",
           [](const server::HttpRequest&, server::HttpResponse& res) { res.body = "{}"; }, false}};
}

// libFuzzer's timer signal interrupts system calls (its handler does not ask for a restart),
// so an interrupted connect goes on in the background: wait for it and read how it ended.
int finish_interrupted_connect(int fd) {
  pollfd p{fd, POLLOUT, 0};
  while (::poll(&p, 1, 10000) < 0)
    if (errno != EINTR) return -1;
  int error = 0;
  socklen_t len = sizeof error;
  if (::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &len) != 0) return -1;
  errno = error;
  return error == 0 ? 0 : -1;
}

int connect_loopback(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  int connected = fd < 0 ? -1 : ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  if (connected != 0 && fd >= 0 && errno == EINTR) connected = finish_interrupted_connect(fd);
  if (connected != 0)
    fuzz::unexpected(std::string("cannot connect to the server: ") + std::strerror(errno));
  timeval t{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &t, sizeof t);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &t, sizeof t);
  return fd;
}

// The input sent whole, then the answer read to the server's close.
std::string exchange(const uint8_t* data, size_t size) {
  const int fd = connect_loopback(loopback().port);
  for (size_t sent = 0; sent < size;) {
    const ssize_t n = ::send(fd, data + sent, size - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the server may answer and close before it has read everything
    sent += static_cast<size_t>(n);
  }
  ::shutdown(fd, SHUT_WR);
  std::string answer;
  char buf[16384];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    answer.append(buf, n);
  }
  ::close(fd);
  return answer;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  camdepth::fuzz::limit_decoded_pixels();
  server::HttpOptions options;
  options.max_body_bytes = 8 << 20;
  options.timeouts.request_s = 5;
  options.timeouts.idle_s = 1;
  LoopbackServer& s = loopback();
  s.http = std::make_unique<server::HttpServer>(routes(), options, nullptr);
  s.port = s.http->bind("127.0.0.1", 0);
  s.serving = std::thread([&s] { s.http->serve(); });
  s.serving.detach();  // for the life of the process, as libFuzzer never returns to main
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string answer = exchange(data, size);
  if (answer.empty()) return 0;  // closed without a request line, or past the timeout
  if (answer.compare(0, 9, "HTTP/1.1 ") != 0 || answer.size() < 12)
    camdepth::fuzz::unexpected("not an HTTP response: " + answer.substr(0, 80));
  const int status = std::atoi(answer.substr(9, 3).c_str());
  // 501 and 505 are httplib's answers to methods and versions it does not speak.
  if (status < 200 || (status >= 500 && status != 501 && status != 505))
    camdepth::fuzz::unexpected("status " + std::to_string(status) + ":\n" + answer.substr(0, 600));
  return 0;
}
