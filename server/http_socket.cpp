#include "server/http_socket.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <openssl/err.h>
#include <openssl/ssl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "server/http.h"

namespace camdepth::server {
namespace {

using Clock = std::chrono::steady_clock;

bool wait_for(int sock, short events, std::chrono::milliseconds timeout) {
  pollfd p{sock, events, 0};
  for (;;) {
    const int n = ::poll(&p, 1, static_cast<int>(std::max<long long>(0, timeout.count())));
    if (n < 0 && errno == EINTR) continue;
    return n > 0;
  }
}

enum class Woken { kSocket, kStop, kTimeout };

// Waits for the socket to be readable or the server to stop (its stop pipe readable).
Woken wait_or_stop(int sock, int stop_fd, std::chrono::milliseconds timeout) {
  pollfd p[2] = {{stop_fd, POLLIN, 0}, {sock, POLLIN, 0}};
  for (;;) {
    const int n = ::poll(p, 2, static_cast<int>(std::max<long long>(0, timeout.count())));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return Woken::kTimeout;
    return p[0].revents ? Woken::kStop : Woken::kSocket;
  }
}

std::chrono::milliseconds until(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(t - Clock::now());
}

std::string address_of(const sockaddr_storage& a, int& port) {
  std::array<char, NI_MAXHOST> host{};
  std::array<char, NI_MAXSERV> serv{};
  if (getnameinfo(reinterpret_cast<const sockaddr*>(&a), sizeof(a), host.data(), host.size(),
                  serv.data(), serv.size(), NI_NUMERICHOST | NI_NUMERICSERV) != 0) {
    port = 0;
    return "";
  }
  port = std::atoi(serv.data());
  return host.data();
}

std::string peer_address(int sock, int& port) {
  sockaddr_storage a{};
  socklen_t len = sizeof(a);
  if (getpeername(sock, reinterpret_cast<sockaddr*>(&a), &len) != 0) return "";
  return address_of(a, port);
}

// Reads and drops what the client still sends after its answer: closing with unread bytes
// would reset the connection and lose the answer it has not read yet (a client told 413 while
// it still uploads, say). Ends when the client closes, after `quiet` without a byte, or after
// `at_most`.
void drain_before_close(int sock, std::chrono::milliseconds quiet,
                        std::chrono::milliseconds at_most) {
  ::shutdown(sock, SHUT_WR);
  std::array<char, 16384> sink{};
  const Clock::time_point end = Clock::now() + at_most;
  for (;;) {
    const auto left = std::min(until(end), quiet);
    if (left.count() <= 0 || !wait_for(sock, POLLIN, left)) break;
    const ssize_t n = ::recv(sock, sink.data(), sink.size(), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
  }
}

// A socket stream with one deadline for the whole request being read, a cap on its header
// bytes and a read buffer (httplib reads header lines a byte at a time).
class GuardedStream final : public httplib::Stream {
 public:
  // ssl: the connection's TLS session over a non-blocking socket, or null for plain HTTP.
  GuardedStream(int sock, const SocketTimeouts& t, int stop_fd, SSL* ssl)
      : sock_(sock), timeouts_(t), stop_fd_(stop_fd), ssl_(ssl) {}

  // Waits for the first byte of the next request: idle_s, or until the server stops.
  bool wait_for_request() {
    if (buffered()) return true;  // pipelined
    return wait_or_stop(sock_, stop_fd_, std::chrono::seconds(timeouts_.idle_s)) == Woken::kSocket;
  }

  void begin_request() {
    deadline_ = Clock::now() + std::chrono::seconds(timeouts_.request_s);
    header_bytes_ = 0;
    header_tail_ = 0;
    in_header_ = true;
    timed_out_ = false;
    header_too_large_ = false;
    close_after_response = false;
  }

  Clock::time_point deadline() const { return deadline_; }
  bool timed_out() const { return timed_out_; }
  bool header_too_large() const { return header_too_large_; }
  bool in_header() const { return in_header_; }
  bool close_after_response = false;

  bool is_readable() const override { return buffered() || wait_readable(); }
  bool is_writable() const override {
    return wait_for(sock_, POLLOUT, std::chrono::seconds(timeouts_.write_s));
  }

  ssize_t read(char* ptr, size_t size) override {
    if (begin_ == end_) {
      if (!wait_readable()) return -1;
      const ssize_t n = recv_some();
      if (n <= 0) return n;
    }
    const size_t n = std::min(size, end_ - begin_);
    std::memcpy(ptr, buffer_.data() + begin_, n);
    begin_ += n;
    return count_header_bytes(ptr, n) ? static_cast<ssize_t>(n) : -1;
  }

  ssize_t write(const char* ptr, size_t size) override {
    if (ssl_) return write_tls(ptr, size);
    if (!is_writable()) return -1;
    for (;;) {
      const ssize_t n = ::send(sock_, ptr, size, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      return n;
    }
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = peer_address(sock_, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage a{};
    socklen_t len = sizeof(a);
    ip = getsockname(sock_, reinterpret_cast<sockaddr*>(&a), &len) == 0 ? address_of(a, port) : "";
  }
  socket_t socket() const override { return sock_; }

 private:
  // Within the request's deadline; a stopping server cuts requests whose header is not in.
  bool wait_readable() const {
    if (ssl_ && SSL_pending(ssl_) > 0) return true;
    const auto left = until(deadline_);
    Woken woken = Woken::kTimeout;
    if (left.count() > 0)
      woken = in_header_ ? wait_or_stop(sock_, stop_fd_, left)
                         : (wait_for(sock_, POLLIN, left) ? Woken::kSocket : Woken::kTimeout);
    if (woken == Woken::kTimeout) timed_out_ = true;
    return woken == Woken::kSocket;
  }

  bool buffered() const { return begin_ < end_ || (ssl_ && SSL_pending(ssl_) > 0); }

  // TLS records arrive whole or not at all: SSL_read may want more bytes than are there.
  ssize_t recv_tls() {
    for (;;) {
      const int n = SSL_read(ssl_, buffer_.data(), static_cast<int>(buffer_.size()));
      if (n > 0) {
        end_ = static_cast<size_t>(n);
        return n;
      }
      const int error = SSL_get_error(ssl_, n);
      if (error == SSL_ERROR_ZERO_RETURN) return 0;
      if (error == SSL_ERROR_WANT_READ && wait_readable()) continue;
      if (error == SSL_ERROR_WANT_WRITE && is_writable()) continue;
      return -1;
    }
  }

  ssize_t write_tls(const char* ptr, size_t size) {
    for (;;) {
      const int n = SSL_write(ssl_, ptr, static_cast<int>(std::min<size_t>(size, 1 << 30)));
      if (n > 0) return n;
      const int error = SSL_get_error(ssl_, n);
      if (error == SSL_ERROR_WANT_WRITE && is_writable()) continue;
      if (error == SSL_ERROR_WANT_READ &&
          wait_for(sock_, POLLIN, std::chrono::seconds(timeouts_.write_s)))
        continue;
      return -1;
    }
  }

  ssize_t recv_some() {
    begin_ = 0;
    end_ = 0;
    if (ssl_) return recv_tls();
    for (;;) {
      const ssize_t n = ::recv(sock_, buffer_.data(), buffer_.size(), 0);
      if (n < 0 && errno == EINTR) continue;
      if (n > 0) end_ = static_cast<size_t>(n);
      return n;
    }
  }

  // Counts bytes until the blank line that ends the header; false past max_header_bytes.
  bool count_header_bytes(const char* p, size_t n) {
    for (size_t i = 0; i < n && in_header_; ++i) {
      header_tail_ = (header_tail_ << 8) | static_cast<unsigned char>(p[i]);
      if ((header_tail_ & 0xffffffffu) == 0x0d0a0d0au || (header_tail_ & 0xffffu) == 0x0a0au)
        in_header_ = false;
      if (++header_bytes_ > timeouts_.max_header_bytes) {
        header_too_large_ = true;
        return false;
      }
    }
    return true;
  }

  const int sock_;
  const SocketTimeouts timeouts_;
  const int stop_fd_;
  SSL* const ssl_;
  std::array<char, 4096> buffer_{};
  size_t begin_ = 0, end_ = 0;
  Clock::time_point deadline_ = Clock::now();
  long long header_bytes_ = 0;
  uint64_t header_tail_ = 0;
  bool in_header_ = true;
  mutable bool timed_out_ = false;
  bool header_too_large_ = false;
};

// The stream of the connection this thread serves, for handlers that run on it.
thread_local GuardedStream* t_stream = nullptr;
// Set while a connection runs on the accepting thread because no thread could be made.
thread_local bool t_no_thread = false;

}  // namespace

ThreadPerConnection::~ThreadPerConnection() { shutdown(); }

void ThreadPerConnection::join_finished() {
  for (auto it = workers_.begin(); it != workers_.end();) {
    if (!it->done->load()) {
      ++it;
      continue;
    }
    it->thread.join();
    it = workers_.erase(it);
  }
}

void ThreadPerConnection::enqueue(std::function<void()> fn) {
  std::lock_guard<std::mutex> lock(mutex_);
  join_finished();
  auto done = std::make_shared<std::atomic<bool>>(false);
  try {
    workers_.push_back({std::thread([fn, done] {
                          fn();
                          done->store(true);
                        }),
                        done});
  } catch (const std::system_error&) {
    // Out of threads: the connection is answered 503 here, on the accepting thread.
    t_no_thread = true;
    fn();
    t_no_thread = false;
  }
}

void ThreadPerConnection::shutdown() {
  std::vector<Worker> all;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    all.swap(workers_);
  }
  for (Worker& w : all) w.thread.join();
}

TlsContext::TlsContext(const std::string& certificate_chain, const std::string& private_key) {
  auto reason = [] {
    std::array<char, 256> text{};
    ERR_error_string_n(ERR_get_error(), text.data(), text.size());
    return std::string(text.data());
  };
  ctx_ = SSL_CTX_new(TLS_server_method());
  if (!ctx_) throw std::runtime_error("cannot make a TLS context: " + reason());
  // A throwing constructor runs no destructor: the context is freed here on every failure.
  auto fail_with = [&](const std::string& message) {
    SSL_CTX_free(ctx_);
    ctx_ = nullptr;
    throw std::runtime_error(message);
  };
  SSL_CTX_set_min_proto_version(ctx_, TLS1_2_VERSION);
  SSL_CTX_set_mode(ctx_, SSL_MODE_ENABLE_PARTIAL_WRITE | SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER);
  if (SSL_CTX_use_certificate_chain_file(ctx_, certificate_chain.c_str()) != 1)
    fail_with("tls_certificate " + certificate_chain + ": " + reason());
  if (SSL_CTX_use_PrivateKey_file(ctx_, private_key.c_str(), SSL_FILETYPE_PEM) != 1)
    fail_with("tls_key " + private_key + " (for tls_certificate " + certificate_chain +
              "): " + reason());
  if (SSL_CTX_check_private_key(ctx_) != 1)
    fail_with("tls_key " + private_key + " does not match tls_certificate " + certificate_chain +
              ": " + reason());
}

TlsContext::~TlsContext() { SSL_CTX_free(ctx_); }

GuardedServer::GuardedServer(ConnectionTable& table, SocketTimeouts timeouts, const TlsContext* tls)
    : table_(table), timeouts_(timeouts), tls_(tls) {
  if (::pipe2(stop_pipe_, O_CLOEXEC) != 0)
    throw std::runtime_error(std::string("cannot make a pipe: ") + std::strerror(errno));
  // httplib writes these into its Keep-Alive response header.
  set_keep_alive_timeout(timeouts.idle_s);
  set_keep_alive_max_count(static_cast<size_t>(timeouts.keep_alive_requests));
  new_task_queue = [] { return new ThreadPerConnection(); };
}

GuardedServer::~GuardedServer() {
  ::close(stop_pipe_[0]);
  ::close(stop_pipe_[1]);
}

void GuardedServer::begin_stop() {
  const char byte = 1;
  (void)!::write(stop_pipe_[1], &byte, 1);  // never read: it stays readable
}

void GuardedServer::listen_backlog(int connections) { ::listen(svr_sock_, connections); }

ConnectionTable::Upload GuardedServer::reserve_upload(long long bytes) {
  const Clock::time_point deadline =
      t_stream ? t_stream->deadline() : Clock::now() + std::chrono::seconds(timeouts_.request_s);
  return table_.reserve_upload(bytes, deadline);
}

void GuardedServer::close_after_response() {
  if (t_stream) t_stream->close_after_response = true;
}

bool GuardedServer::request_timed_out() { return t_stream && t_stream->timed_out(); }

bool GuardedServer::header_too_large() { return t_stream && t_stream->header_too_large(); }

bool GuardedServer::process_and_close_socket(socket_t sock) {
  int port = 0;
  const std::string client = peer_address(sock, port);
  std::string reason = "no thread could be started for it";
  ConnectionTable::Ticket ticket;
  if (!t_no_thread) ticket = table_.admit(client, reason);
  if (!ticket) {
    if (tls_)
      ::close(sock);
    else
      refuse(sock, reason);
    return false;
  }
  SSL* ssl = tls_ ? accept_tls(sock) : nullptr;
  if (tls_ && !ssl) {
    ticket = {};
    ::close(sock);
    return false;
  }
  GuardedStream stream(sock, timeouts_, stop_pipe_[0], ssl);
  t_stream = &stream;
  bool ok = false;
  for (int left = timeouts_.keep_alive_requests; left > 0; --left) {
    if (!stream.wait_for_request()) break;
    stream.begin_request();
    bool closed = false;
    ok = process_request(stream, left == 1, closed, nullptr);
    if (stream.timed_out()) table_.count_read_timeout();
    // A header that did not arrive whole leaves the stream mid-request: close, rather than
    // read the rest as the next request.
    if (!ok || closed || stream.close_after_response || stream.in_header()) break;
  }
  t_stream = nullptr;
  if (stream.close_after_response)
    drain_before_close(sock, std::chrono::seconds(2), std::chrono::seconds(timeouts_.request_s));
  else
    ::shutdown(sock, SHUT_RDWR);
  if (ssl) {
    SSL_shutdown(ssl);  // one close_notify, not waiting for the client's
    SSL_free(ssl);
  }
  // The place is free before the client can see the close, so that it may connect again.
  ticket = {};
  ::close(sock);
  return ok;
}

SSL* GuardedServer::accept_tls(socket_t sock) const {
  ::fcntl(sock, F_SETFL, ::fcntl(sock, F_GETFL) | O_NONBLOCK);
  SSL* ssl = SSL_new(tls_->get());
  if (!ssl || SSL_set_fd(ssl, sock) != 1) {
    SSL_free(ssl);
    return nullptr;
  }
  const Clock::time_point deadline = Clock::now() + std::chrono::seconds(timeouts_.request_s);
  for (;;) {
    const int done = SSL_accept(ssl);
    if (done == 1) return ssl;
    const int error = SSL_get_error(ssl, done);
    const short events = error == SSL_ERROR_WANT_READ    ? POLLIN
                         : error == SSL_ERROR_WANT_WRITE ? POLLOUT
                                                         : 0;
    const auto left = until(deadline);
    if (!events || left.count() <= 0 || !wait_for(sock, events, left)) {
      SSL_free(ssl);
      return nullptr;
    }
  }
}

// 503 with Retry-After, before reading the request (the client may send it meanwhile: it is
// dropped for a moment, not left to reset the connection).
void GuardedServer::refuse(socket_t sock, const std::string& reason) {
  const HttpResponse problem =
      problem_response(503, "too-many-connections", "Service Unavailable",
                       "too many connections: " + reason + "; retry later", "");
  const std::string response =
      "HTTP/1.1 503 Service Unavailable\r\nContent-Type: " + problem.content_type +
      "\r\nRetry-After: " + std::to_string(timeouts_.retry_after_s) +
      "\r\nConnection: close\r\nContent-Length: " + std::to_string(problem.body.size()) +
      "\r\n\r\n" + problem.body;
  if (wait_for(sock, POLLOUT, std::chrono::seconds(1)))
    (void)::send(sock, response.data(), response.size(), MSG_NOSIGNAL);
  drain_before_close(sock, std::chrono::milliseconds(200), std::chrono::seconds(1));
  ::close(sock);
  // One line a second at most: a flood of refusals must not flood the log.
  const auto now = Clock::now().time_since_epoch().count();
  auto last = last_refusal_log_.load();
  if (now - last > std::chrono::duration_cast<Clock::duration>(std::chrono::seconds(1)).count() &&
      last_refusal_log_.compare_exchange_strong(last, now))
    std::fprintf(stderr, "camdepthd: refused a connection: %s\n", reason.c_str());
}

}  // namespace camdepth::server
