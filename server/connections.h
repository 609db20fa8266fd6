#pragma once
// What camdepthd lets its HTTP clients hold: open connections (in all and per client address)
// and the request bodies being received. The HTTP layer asks here before it serves a
// connection or reads a body, so that slow or many clients cannot use up the daemon's threads
// or memory.
//
// Thread-safety: every method may be called from any thread.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

namespace camdepth::server {

struct ConnectionLimits {
  int max_connections = 1024;              // open at once, all clients together
  int max_per_client = 0;                  // open at once from one address; 0: no limit
  long long max_upload_bytes = 1ll << 30;  // request bodies being received or held, in all
  // Requests a second from one address, with a burst of as many (at least one); 0: no limit.
  double max_request_rate_per_client = 0;
};

// How long a connection may take over each part, and what a refusal says (server/http_socket.h).
struct SocketTimeouts {
  int request_s = 30;  // from a request's first byte to its last
  int idle_s = 5;      // a keep-alive connection waiting for its next request
  int write_s = 30;
  int max_header_bytes = 32 << 10;
  int keep_alive_requests = 100;
  int retry_after_s = 1;
};

struct ConnectionCounts {
  int open = 0;
  uint64_t accepted = 0;
  uint64_t refused = 0;        // over a connection limit
  uint64_t read_timeouts = 0;  // cut because a request did not arrive within its deadline
  uint64_t rate_limited = 0;   // requests refused over a client's request rate
};

class ConnectionTable {
 public:
  explicit ConnectionTable(ConnectionLimits limits);

  // A place for one connection; empty (false) when a limit is reached. The reason says which.
  class Ticket {
   public:
    Ticket() = default;
    Ticket(Ticket&& other) noexcept;
    Ticket& operator=(Ticket&& other) noexcept;
    ~Ticket();
    explicit operator bool() const { return table_ != nullptr; }

   private:
    friend class ConnectionTable;
    Ticket(ConnectionTable* table, std::string client);
    ConnectionTable* table_ = nullptr;
    std::string client_;
  };
  Ticket admit(const std::string& client, std::string& reason);

  // Room for a body of `bytes`, waited for until `deadline`; released by the Upload's end.
  class Upload {
   public:
    Upload() = default;
    Upload(Upload&& other) noexcept;
    Upload& operator=(Upload&& other) noexcept;
    ~Upload();
    explicit operator bool() const { return table_ != nullptr; }

   private:
    friend class ConnectionTable;
    Upload(ConnectionTable* table, long long bytes) : table_(table), bytes_(bytes) {}
    ConnectionTable* table_ = nullptr;
    long long bytes_ = 0;
  };
  Upload reserve_upload(long long bytes, std::chrono::steady_clock::time_point deadline);

  // Takes one request from the client's allowance: 0 when it may run, else the seconds until
  // it may (token bucket per address).
  double take_request(const std::string& client);

  void count_read_timeout();
  ConnectionCounts counts() const;
  const ConnectionLimits& limits() const { return limits_; }

 private:
  void release(const std::string& client);
  void release_upload(long long bytes);

  const ConnectionLimits limits_;
  mutable std::mutex mutex_;
  std::condition_variable upload_freed_;
  std::map<std::string, int> per_client_;
  struct Allowance {
    double tokens = 0;
    std::chrono::steady_clock::time_point refilled;
  };
  std::map<std::string, Allowance> allowances_;
  long long upload_bytes_ = 0;
  ConnectionCounts counts_;
};

}  // namespace camdepth::server
