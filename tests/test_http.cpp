// HttpServer: serve() and stop() in either order and at any moment; a route answers between.
#include <gtest/gtest.h>
#include <httplib.h>

#include <thread>

#include "server/http.h"

namespace camdepth::server {
namespace {

std::vector<Route> hello_route() {
  return {{"GET", "/hello", "hello", [](const HttpRequest&, HttpResponse& res) {
             res.body = "hi";
             res.content_type = "text/plain";
           }}};
}

TEST(HttpServer, AStopBeforeServeMakesServeReturnAtOnce) {
  HttpServer server(hello_route(), HttpOptions{}, nullptr);
  server.bind("127.0.0.1", 0);
  server.stop();
  server.serve();  // would block in accept if the stop had been lost
}

// A daemon whose model fails to load stops its server microseconds after starting it; that
// stop used to be lost while httplib's loop was still starting (ctest's timeout catches a hang).
TEST(HttpServer, AStopWhileServeIsStartingIsNotLost) {
  for (int i = 0; i < 200; ++i) {
    HttpServer server(hello_route(), HttpOptions{}, nullptr);
    server.bind("127.0.0.1", 0);
    std::thread serving([&server] { server.serve(); });
    if (i % 2) std::this_thread::yield();
    server.stop();
    serving.join();
  }
}

TEST(HttpServer, AnswersARouteUntilStopped) {
  HttpServer server(hello_route(), HttpOptions{}, nullptr);
  const int port = server.bind("127.0.0.1", 0);
  std::thread serving([&server] { server.serve(); });
  httplib::Client client("127.0.0.1", port);
  httplib::Result res = client.Get("/hello");
  for (int tries = 0; !res && tries < 100; ++tries) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    res = client.Get("/hello");
  }
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->body, "hi");
  server.stop();
  serving.join();
  EXPECT_FALSE(httplib::Client("127.0.0.1", port).Get("/hello"));
}

}  // namespace
}  // namespace camdepth::server
