#include "server/connections.h"

#include <algorithm>
#include <iterator>
#include <utility>

namespace camdepth::server {

ConnectionTable::ConnectionTable(ConnectionLimits limits) : limits_(limits) {}

ConnectionTable::Ticket::Ticket(ConnectionTable* table, std::string client)
    : table_(table), client_(std::move(client)) {}

ConnectionTable::Ticket::Ticket(Ticket&& other) noexcept
    : table_(std::exchange(other.table_, nullptr)), client_(std::move(other.client_)) {}

ConnectionTable::Ticket& ConnectionTable::Ticket::operator=(Ticket&& other) noexcept {
  if (this != &other) {
    if (table_) table_->release(client_);
    table_ = std::exchange(other.table_, nullptr);
    client_ = std::move(other.client_);
  }
  return *this;
}

ConnectionTable::Ticket::~Ticket() {
  if (table_) table_->release(client_);
}

ConnectionTable::Ticket ConnectionTable::admit(const std::string& client, std::string& reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (counts_.open >= limits_.max_connections) {
    ++counts_.refused;
    reason = std::to_string(counts_.open) + " connections are open (max_connections " +
             std::to_string(limits_.max_connections) + ")";
    return {};
  }
  int& mine = per_client_[client];
  if (limits_.max_per_client > 0 && mine >= limits_.max_per_client) {
    ++counts_.refused;
    reason = std::to_string(mine) + " connections are open from " + client +
             " (max_connections_per_client " + std::to_string(limits_.max_per_client) + ")";
    return {};
  }
  ++mine;
  ++counts_.open;
  ++counts_.accepted;
  return Ticket(this, client);
}

void ConnectionTable::release(const std::string& client) {
  std::lock_guard<std::mutex> lock(mutex_);
  --counts_.open;
  const auto it = per_client_.find(client);
  if (it != per_client_.end() && --it->second <= 0) per_client_.erase(it);
}

ConnectionTable::Upload::Upload(Upload&& other) noexcept
    : table_(std::exchange(other.table_, nullptr)), bytes_(other.bytes_) {}

ConnectionTable::Upload& ConnectionTable::Upload::operator=(Upload&& other) noexcept {
  if (this != &other) {
    if (table_) table_->release_upload(bytes_);
    table_ = std::exchange(other.table_, nullptr);
    bytes_ = other.bytes_;
  }
  return *this;
}

ConnectionTable::Upload::~Upload() {
  if (table_) table_->release_upload(bytes_);
}

ConnectionTable::Upload ConnectionTable::reserve_upload(
    long long bytes, std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mutex_);
  // A body larger than the whole budget could never fit; the body limit, checked against this
  // budget at start-up, refuses such requests before they get here.
  const bool fits = upload_freed_.wait_until(lock, deadline, [&] {
    return upload_bytes_ == 0 || upload_bytes_ + bytes <= limits_.max_upload_bytes;
  });
  if (!fits) return {};
  upload_bytes_ += bytes;
  return Upload(this, bytes);
}

void ConnectionTable::release_upload(long long bytes) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    upload_bytes_ -= bytes;
  }
  upload_freed_.notify_all();
}

double ConnectionTable::take_request(const std::string& client) {
  const double rate = limits_.max_request_rate_per_client;
  if (rate <= 0) return 0;
  const double burst = std::max(1.0, rate);
  const auto now = std::chrono::steady_clock::now();
  auto refill = [&](const Allowance& a) {
    return std::min(burst,
                    a.tokens + std::chrono::duration<double>(now - a.refilled).count() * rate);
  };
  std::lock_guard<std::mutex> lock(mutex_);
  // Addresses whose allowance is full again are forgotten, so the table stays small.
  if (allowances_.size() > 4096)
    for (auto it = allowances_.begin(); it != allowances_.end();)
      it = refill(it->second) >= burst ? allowances_.erase(it) : std::next(it);
  auto [it, fresh] = allowances_.try_emplace(client, Allowance{burst, now});
  Allowance& a = it->second;
  if (!fresh) {
    a.tokens = refill(a);
    a.refilled = now;
  }
  if (a.tokens >= 1) {
    a.tokens -= 1;
    return 0;
  }
  ++counts_.rate_limited;
  return (1 - a.tokens) / rate;
}

void ConnectionTable::count_read_timeout() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++counts_.read_timeouts;
}

ConnectionCounts ConnectionTable::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

}  // namespace camdepth::server
