// ConnectionTable: the connection limits and the upload budget of camdepthd, with threads.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "server/connections.h"

namespace camdepth::server {
namespace {

using Clock = std::chrono::steady_clock;

ConnectionLimits limits(int total, int per_client, long long upload) {
  ConnectionLimits l;
  l.max_connections = total;
  l.max_per_client = per_client;
  l.max_upload_bytes = upload;
  return l;
}

TEST(ConnectionTable, RefusesPastTheTotalLimitAndFreesOnRelease) {
  ConnectionTable table(limits(3, 0, 1 << 20));
  std::string reason;
  std::vector<ConnectionTable::Ticket> held;
  for (int i = 0; i < 3; ++i) {
    held.push_back(table.admit("10.0.0." + std::to_string(i), reason));
    EXPECT_TRUE(held.back());
  }
  EXPECT_FALSE(table.admit("10.0.0.9", reason));
  EXPECT_NE(reason.find("max_connections 3"), std::string::npos) << reason;
  EXPECT_EQ(table.counts().open, 3);
  held.pop_back();
  EXPECT_TRUE(table.admit("10.0.0.9", reason));  // a temporary: released at once
  const ConnectionCounts c = table.counts();
  EXPECT_EQ(c.open, 2);
  EXPECT_EQ(c.accepted, 4u);
  EXPECT_EQ(c.refused, 1u);
}

TEST(ConnectionTable, LimitsEachClientOnItsOwn) {
  ConnectionTable table(limits(100, 2, 1 << 20));
  std::string reason;
  ConnectionTable::Ticket a1 = table.admit("10.0.0.1", reason);
  ConnectionTable::Ticket a2 = table.admit("10.0.0.1", reason);
  EXPECT_TRUE(a1 && a2);
  EXPECT_FALSE(table.admit("10.0.0.1", reason));
  EXPECT_NE(reason.find("from 10.0.0.1"), std::string::npos) << reason;
  EXPECT_TRUE(table.admit("10.0.0.2", reason));
  ConnectionTable::Ticket moved = std::move(a1);  // a move keeps the place
  EXPECT_FALSE(table.admit("10.0.0.1", reason));
  moved = ConnectionTable::Ticket();
  EXPECT_TRUE(table.admit("10.0.0.1", reason));
}

TEST(ConnectionTable, UploadsWaitForRoomUntilTheirDeadline) {
  ConnectionTable table(limits(10, 0, 1000));
  ConnectionTable::Upload big = table.reserve_upload(700, Clock::now());
  ASSERT_TRUE(big);
  EXPECT_TRUE(table.reserve_upload(300, Clock::now()));  // fits beside it
  EXPECT_FALSE(table.reserve_upload(301, Clock::now() + std::chrono::milliseconds(50)));

  // A waiting upload gets its room when the big one ends.
  std::atomic<bool> got{false};
  std::thread waiter([&] {
    got = static_cast<bool>(table.reserve_upload(600, Clock::now() + std::chrono::seconds(60)));
  });
  big = ConnectionTable::Upload();
  waiter.join();
  EXPECT_TRUE(got.load());
}

TEST(ConnectionTable, ABodyLargerThanTheBudgetStillRunsAlone) {
  ConnectionTable table(limits(10, 0, 1000));
  ConnectionTable::Upload alone = table.reserve_upload(5000, Clock::now());
  EXPECT_TRUE(alone);
  EXPECT_FALSE(table.reserve_upload(1, Clock::now()));
}

TEST(ConnectionTable, RequestRatePerClientIsATokenBucket) {
  ConnectionLimits l = limits(10, 0, 1000);
  l.max_request_rate_per_client = 5;
  ConnectionTable table(l);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(table.take_request("10.0.0.1"), 0) << i;  // the burst
  const double wait = table.take_request("10.0.0.1");
  EXPECT_GT(wait, 0);
  EXPECT_LE(wait, 0.2 + 1e-9);                   // one token comes every 1/5 s
  EXPECT_EQ(table.take_request("10.0.0.2"), 0);  // another address has its own allowance
  std::this_thread::sleep_for(std::chrono::milliseconds(250));
  EXPECT_EQ(table.take_request("10.0.0.1"), 0);
  EXPECT_EQ(table.counts().rate_limited, 1u);

  ConnectionTable unlimited(limits(10, 0, 1000));
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(unlimited.take_request("10.0.0.1"), 0);
}

TEST(ConnectionTable, CountsStayExactUnderThreads) {
  ConnectionTable table(limits(8, 0, 1 << 20));
  std::atomic<int> admitted{0}, refused{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&, t] {
      std::string reason;
      for (int i = 0; i < 2000; ++i) {
        ConnectionTable::Ticket ticket = table.admit("10.0.0." + std::to_string(t % 3), reason);
        (ticket ? admitted : refused)++;
        ConnectionTable::Upload upload =
            table.reserve_upload(100, Clock::now() + std::chrono::seconds(10));
        EXPECT_TRUE(upload);
      }
    });
  for (std::thread& t : threads) t.join();
  const ConnectionCounts c = table.counts();
  EXPECT_EQ(c.open, 0);
  EXPECT_EQ(c.accepted, static_cast<uint64_t>(admitted.load()));
  EXPECT_EQ(c.refused, static_cast<uint64_t>(refused.load()));
  EXPECT_EQ(admitted + refused, 16000);
  EXPECT_EQ(refused.load(), 0);  // 8 threads never hold more than 8 places
}

}  // namespace
}  // namespace camdepth::server
