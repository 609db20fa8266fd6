#pragma once
// How camdepthd holds a connection under cpp-httplib (included by server/http*.cpp only).
//
// httplib serves each connection on a worker of a fixed pool and times out single reads only,
// so a client that trickles a header line every few seconds holds a worker for ever: 256 such
// clients kept every other request waiting (slow-loris). Here each connection has its own
// thread, up to a limit, and the connection loop is camdepthd's own:
//   - a whole request (headers and body) must arrive within request_timeout_s of its first
//     byte, and its headers may take at most max_header_bytes;
//   - a keep-alive connection waits idle_timeout_s for its next request;
//   - a connection over a limit gets 503 with Retry-After and is closed;
//   - when the server stops, connections that have not sent a complete header are closed and
//     those that have are answered;
//   - with TLS, the handshake is bounded by the same deadline (a connection over a limit is
//     closed without an answer: there is no session to send one in).
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/connections.h"

namespace camdepth::server {

// The daemon's certificate chain and private key, loaded once. Throws std::runtime_error
// naming the file and OpenSSL's reason when they cannot be used together.
class TlsContext {
 public:
  TlsContext(const std::string& certificate_chain, const std::string& private_key);
  ~TlsContext();
  TlsContext(const TlsContext&) = delete;
  TlsContext& operator=(const TlsContext&) = delete;
  SSL_CTX* get() const { return ctx_; }

 private:
  SSL_CTX* ctx_ = nullptr;
};

// One thread per connection; shutdown() waits for all of them.
class ThreadPerConnection : public httplib::TaskQueue {
 public:
  ~ThreadPerConnection() override;
  void enqueue(std::function<void()> fn) override;
  void shutdown() override;

 private:
  struct Worker {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  void join_finished();  // with mutex_ held
  std::mutex mutex_;
  std::vector<Worker> workers_;
};

class GuardedServer : public httplib::Server {
 public:
  // tls: serve HTTPS with it (kept by the caller), or null for plain HTTP.
  GuardedServer(ConnectionTable& table, SocketTimeouts timeouts, const TlsContext* tls);
  ~GuardedServer() override;

  // Wakes every connection waiting for a request or a header, to close; call before stop().
  void begin_stop();
  // httplib listens with a backlog of 5, too few for a burst of connections; call after bind.
  void listen_backlog(int connections);

  // Room for the body of the request this thread is reading, waited for until that request's
  // deadline; empty when it did not come in time.
  ConnectionTable::Upload reserve_upload(long long bytes);
  // Closes this thread's connection after its response (a body left unread, say).
  static void close_after_response();
  // Whether the request this thread is reading ran past its deadline, or its header past
  // max_header_bytes.
  static bool request_timed_out();
  static bool header_too_large();

 private:
  bool process_and_close_socket(socket_t sock) override;
  void refuse(socket_t sock, const std::string& reason);
  // The TLS handshake within request_timeout_s; null when it fails.
  SSL* accept_tls(socket_t sock) const;

  ConnectionTable& table_;
  const SocketTimeouts timeouts_;
  const TlsContext* const tls_;
  int stop_pipe_[2] = {-1, -1};
  std::atomic<std::chrono::steady_clock::rep> last_refusal_log_{0};
};

}  // namespace camdepth::server
