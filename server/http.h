#pragma once
// A small HTTP server over cpp-httplib: one route table, requests and responses as plain
// structs, one place that turns exceptions into RFC 9457 problem bodies, one log line per
// request on stderr. Nothing outside server/http*.cpp includes httplib; how connections are
// held (threads, deadlines, limits) is server/http_socket.h.
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "server/connections.h"

namespace camdepth::server {

// Views into the request as httplib holds it, valid while the handler runs: bodies are
// megabytes, and a handler copies only what it keeps.
struct FormPart {
  std::string_view content;
  std::string filename, content_type;
};

struct HttpRequest {
  std::string id;  // X-Request-Id as sent, or one made up
  std::string method, path;
  std::map<std::string, std::string> headers;               // names in lower case
  std::string_view body;                                    // empty for multipart bodies
  std::map<std::string, FormPart> parts;                    // multipart/form-data parts by name
  std::multimap<std::string, std::string> duplicate_parts;  // names given more than once
  std::string header(const std::string& lower_case_name) const;
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::map<std::string, std::string> headers;
  std::string log_note;  // extra words for the request's log line (e.g. the image size)
};

// Thrown by handlers; becomes an application/problem+json response.
struct HttpError : std::runtime_error {
  HttpError(int status, std::string slug, std::string title, const std::string& detail,
            std::map<std::string, std::string> headers = {})
      : std::runtime_error(detail),
        status(status),
        slug(std::move(slug)),
        title(std::move(title)),
        headers(std::move(headers)) {}
  int status;
  std::string slug, title;
  std::map<std::string, std::string> headers;
};

struct Route {
  std::string method;  // GET or POST
  std::string path;
  std::string name;  // the endpoint label in metrics
  std::function<void(const HttpRequest&, HttpResponse&)> handler;
  bool rate_limited = true;  // false: exempt from the per-client request rate (health probes)
};

struct HttpOptions {
  long long max_body_bytes = 64ll << 20;
  ConnectionLimits limits;
  SocketTimeouts timeouts;
  std::string tls_certificate, tls_key;  // both set: HTTPS (PEM files)
};

// Called after every response, for metrics: endpoint name ("" for no route), status, seconds.
using RequestObserver = std::function<void(const std::string&, int, double)>;

HttpResponse problem_response(int status, const std::string& slug, const std::string& title,
                              const std::string& detail, const std::string& instance);

class HttpServer {
 public:
  HttpServer(std::vector<Route> routes, HttpOptions options, RequestObserver observer);
  ~HttpServer();
  // Binds host:port (0: any free port) and returns the port; throws if it cannot.
  int bind(const std::string& host, int port);
  void serve();  // blocks until stop(); requests already accepted are answered first
  void stop();
  ConnectionCounts connections() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace camdepth::server
