#include "server/http.h"

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "proto/wire.h"
#include "server/http_socket.h"

namespace camdepth::server {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// The errors httplib answers itself, before any route runs.
struct HttplibError {
  int status;
  const char* title;
  const char* slug;
};
const HttplibError kHttplibErrors[] = {
    {400, "Bad Request", "malformed-request"},
    {404, "Not Found", "not-found"},
    {405, "Method Not Allowed", "method-not-allowed"},
    {408, "Request Timeout", "request-timeout"},
    {413, "Content Too Large", "too-large"},
    {414, "URI Too Long", "uri-too-long"},
    {431, "Request Header Fields Too Large", "header-too-large"},
};

HttplibError httplib_error(int status) {
  for (const HttplibError& e : kHttplibErrors)
    if (e.status == status) return e;
  if (status >= 500) return {status, "Internal Server Error", "internal"};
  return {status, "Bad Request", "malformed-request"};
}

// A request's body as read by a content reader: raw, or its multipart parts.
struct ReceivedBody {
  std::string raw;
  httplib::MultipartFormDataItems parts;
};

HttpRequest convert(const httplib::Request& r, const std::string& id, const ReceivedBody& body) {
  HttpRequest req;
  req.id = id;
  req.method = r.method;
  req.path = r.path;
  for (const auto& [k, v] : r.headers) req.headers[lower(k)] = v;
  req.body = body.raw;
  for (const httplib::MultipartFormData& part : body.parts) {
    if (req.parts.count(part.name)) {
      req.duplicate_parts.emplace(part.name, part.content);
      continue;
    }
    req.parts[part.name] = FormPart{part.content, part.filename, part.content_type};
  }
  return req;
}

// The body a request declares, or the most it may send when it does not say (chunked).
long long declared_body_bytes(const httplib::Request& r, long long max_body_bytes) {
  const std::string length = r.get_header_value("Content-Length");
  if (length.empty()) return max_body_bytes;
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(length.c_str(), &end, 10);
  if (errno != 0 || *end != '\0' || n < 0) return max_body_bytes;
  return n;
}

void apply(HttpResponse&& from, httplib::Response& to) {
  to.status = from.status;
  for (const auto& [k, v] : from.headers) to.set_header(k, v);
  to.set_header("Content-Type", from.content_type);
  to.body = std::move(from.body);  // megabytes: moved, not copied
}

}  // namespace

std::string HttpRequest::header(const std::string& name) const {
  const auto it = headers.find(name);
  return it == headers.end() ? "" : it->second;
}

HttpResponse problem_response(int status, const std::string& slug, const std::string& title,
                              const std::string& detail, const std::string& instance) {
  HttpResponse r;
  r.status = status;
  r.content_type = "application/problem+json";
  nlohmann::json body = {{"type", proto::problem_type(slug)},
                         {"title", title},
                         {"status", status},
                         {"detail", detail}};
  if (!instance.empty()) body["instance"] = "urn:camdepth:request:" + instance;
  // A detail may quote the client's bytes (a JSON parser's "last read"): bytes that are not
  // UTF-8 become U+FFFD rather than an exception that would turn a 400 into a 500.
  r.body = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return r;
}

struct HttpServer::Impl {
  explicit Impl(const HttpOptions& o)
      : options(o),
        table(o.limits),
        tls(o.tls_certificate.empty() ? nullptr
                                      : std::make_unique<TlsContext>(o.tls_certificate, o.tls_key)),
        server(table, o.timeouts, tls.get()) {}
  const HttpOptions options;
  ConnectionTable table;
  const std::unique_ptr<TlsContext> tls;
  GuardedServer server;
  std::vector<Route> routes;
  RequestObserver observer;
  std::atomic<uint64_t> next_id{1};
  // httplib's stop() does nothing until its accept loop runs, so serve() and stop() agree here
  // on whether there is a loop to stop.
  std::mutex serve_mutex;
  bool serving = false;
  bool stop_requested = false;
  std::atomic<bool> serve_returned{false};

  std::string request_id(const httplib::Request& r) {
    const std::string sent = r.get_header_value("X-Request-Id");
    if (!sent.empty() && sent.size() <= 128) return sent;
    return std::to_string(next_id++);
  }

  // Runs one route's handler; every failure becomes a problem body.
  HttpResponse dispatch(const Route& route, const HttpRequest& req) {
    HttpResponse res;
    try {
      route.handler(req, res);
    } catch (const HttpError& e) {
      res = problem_response(e.status, e.slug, e.title, e.what(), req.id);
      res.headers = e.headers;
    } catch (const std::exception& e) {
      res = problem_response(500, "internal", "Internal Server Error", e.what(), req.id);
    }
    return res;
  }

  void log(const HttpRequest& req, const HttpResponse& res, double seconds) {
    std::fprintf(stderr, "request id=%s %s %s%s%s status=%d latency=%.4fs\n", req.id.c_str(),
                 req.method.c_str(), req.path.c_str(), res.log_note.empty() ? "" : " ",
                 res.log_note.c_str(), res.status, seconds);
  }

  void handle(const Route& route, const httplib::Request& r, const ReceivedBody& body,
              httplib::Response& out) {
    const auto start = std::chrono::steady_clock::now();
    const HttpRequest req = convert(r, request_id(r), body);
    HttpResponse res;
    try {
      check_rate(route, r);
      res = dispatch(route, req);
    } catch (const HttpError& e) {
      res = problem_response(e.status, e.slug, e.title, e.what(), req.id);
      res.headers = e.headers;
    }
    finish(route.name, req, std::move(res), start, out);
  }

  // 429 past the client's request rate, before anything else is done for the request.
  void check_rate(const Route& route, const httplib::Request& r) {
    if (!route.rate_limited) return;
    const double wait = table.take_request(r.remote_addr);
    if (wait <= 0) return;
    char rate[32];
    std::snprintf(rate, sizeof rate, "%g", options.limits.max_request_rate_per_client);
    throw HttpError(
        429, "rate-limited", "Too Many Requests",
        std::string("more than ") + rate + " requests a second from " + r.remote_addr +
            " (max_request_rate_per_client); retry later",
        {{"Retry-After", std::to_string(std::max(1, static_cast<int>(std::ceil(wait))))}});
  }

  void finish(const std::string& endpoint, const HttpRequest& req, HttpResponse&& res,
              std::chrono::steady_clock::time_point start, httplib::Response& out) {
    res.headers["X-Request-Id"] = req.id;
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    log(req, res, seconds);
    if (observer) observer(endpoint, res.status, seconds);
    apply(std::move(res), out);
  }

  // Answers without reading the body; the connection is closed after it, since the unread
  // body would otherwise be taken for the next request.
  void refuse_body(const std::string& endpoint, const httplib::Request& r, HttpError e,
                   httplib::Response& out) {
    const auto start = std::chrono::steady_clock::now();
    const HttpRequest req = convert(r, request_id(r), {});
    HttpResponse res = problem_response(e.status, e.slug, e.title, e.what(), req.id);
    res.headers = e.headers;
    res.headers["Connection"] = "close";
    GuardedServer::close_after_response();
    finish(endpoint, req, std::move(res), start, out);
  }

  // A request with a body: room for it first (so that uploads cannot take all the memory),
  // then the body, then the route.
  void handle_body(const Route* route, const httplib::Request& r, httplib::Response& out,
                   const httplib::ContentReader& reader) {
    const std::string endpoint = route ? route->name : "";
    const long long declared = declared_body_bytes(r, options.max_body_bytes);
    if (declared > options.max_body_bytes)
      return refuse_body(endpoint, r,
                         HttpError(413, "too-large", "Content Too Large",
                                   "the request body is over the size limit (max_body_bytes " +
                                       std::to_string(options.max_body_bytes) + ")"),
                         out);
    if (!route)
      return refuse_body(
          endpoint, r,
          HttpError(404, "not-found", "Not Found", "no route for " + r.method + " " + r.path), out);
    try {
      check_rate(*route, r);
    } catch (const HttpError& e) {
      return refuse_body(endpoint, r, e, out);
    }
    const ConnectionTable::Upload upload = server.reserve_upload(declared);
    if (!upload)
      return refuse_body(
          endpoint, r,
          HttpError(503, "uploads-full", "Service Unavailable",
                    "the daemon is receiving as many request bodies as it may hold "
                    "(max_upload_bytes " +
                        std::to_string(options.limits.max_upload_bytes) + "); retry later",
                    {{"Retry-After", std::to_string(options.timeouts.retry_after_s)}}),
          out);
    ReceivedBody body;
    if (!read_body(r, reader, body)) {
      const int status = out.status;
      out.status = -1;
      return refuse_body(endpoint, r, unread_body_error(status), out);
    }
    handle(*route, r, body, out);
  }

  static bool read_body(const httplib::Request& r, const httplib::ContentReader& reader,
                        ReceivedBody& body) {
    if (!r.is_multipart_form_data())
      return reader([&](const char* data, size_t n) {
        body.raw.append(data, n);
        return true;
      });
    return reader(
        [&](const httplib::MultipartFormData& part) {
          body.parts.push_back(part);
          return true;
        },
        [&](const char* data, size_t n) {
          body.parts.back().content.append(data, n);
          return true;
        });
  }

  // Why httplib could not read a body (it sets 413 or 400).
  static HttpError unread_body_error(int status) {
    if (status == 413)
      return HttpError(413, "too-large", "Content Too Large",
                       "the request body is over the size limit");
    if (GuardedServer::request_timed_out())
      return HttpError(408, "request-timeout", "Request Timeout",
                       "the request did not arrive within request_timeout_s");
    return HttpError(400, "malformed-request", "Bad Request", "the request body could not be read");
  }

  // Errors httplib answers itself (no route, body too large, malformed framing) get a problem
  // body too; responses a handler already filled are left alone.
  httplib::Server::HandlerResponse on_error(const httplib::Request& r, httplib::Response& out) {
    if (!out.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const std::string id = request_id(r);
    // httplib answers 400 to a header it could not read; camdepthd knows why.
    if (out.status == 400 && GuardedServer::request_timed_out()) out.status = 408;
    if (out.status == 400 && GuardedServer::header_too_large()) out.status = 431;
    std::string detail = "no route for " + r.method + " " + r.path;
    if (out.status == 408) detail = "the request did not arrive within request_timeout_s";
    if (out.status == 431) detail = "the request header is over max_header_bytes";
    if (out.status == 413) detail = "the request body is over the size limit";
    if (out.status == 400) detail = "the request could not be parsed";
    if (out.status >= 500) detail = "the server failed while answering " + r.method + " " + r.path;
    const HttplibError e = httplib_error(out.status);
    HttpResponse res = problem_response(out.status, e.slug, e.title, detail, id);
    res.headers["X-Request-Id"] = id;
    apply(std::move(res), out);
    std::fprintf(stderr, "request id=%s %s %s status=%d\n", id.c_str(), r.method.c_str(),
                 r.path.c_str(), out.status);
    if (observer) observer("", out.status, 0);
    return httplib::Server::HandlerResponse::Handled;
  }
};

HttpServer::HttpServer(std::vector<Route> routes, HttpOptions options, RequestObserver observer)
    : impl_(std::make_unique<Impl>(options)) {
  impl_->routes = std::move(routes);
  impl_->observer = std::move(observer);
  httplib::Server& s = impl_->server;
  s.set_payload_max_length(static_cast<size_t>(options.max_body_bytes));
  for (const Route& route : impl_->routes) {
    const std::string pattern = route.path;  // literal paths: no regex characters in them
    auto handler = [this, &route](const httplib::Request& r, httplib::Response& out) {
      impl_->handle(route, r, {}, out);
    };
    auto body_handler = [this, &route](const httplib::Request& r, httplib::Response& out,
                                       const httplib::ContentReader& reader) {
      impl_->handle_body(&route, r, out, reader);
    };
    if (route.method == "GET") s.Get(pattern, handler);
    if (route.method == "POST") s.Post(pattern, handler).Post(pattern, body_handler);
  }
  // A body sent to no route is answered unread, rather than read whole by httplib first.
  auto no_route = [this](const httplib::Request& r, httplib::Response& out,
                         const httplib::ContentReader& reader) {
    impl_->handle_body(nullptr, r, out, reader);
  };
  s.Post(".*", no_route).Put(".*", no_route).Patch(".*", no_route).Delete(".*", no_route);
  s.set_error_handler(httplib::Server::HandlerWithResponse(
      [this](const httplib::Request& r, httplib::Response& out) {
        return impl_->on_error(r, out);
      }));
  s.set_exception_handler([](const httplib::Request&, httplib::Response& out, std::exception_ptr) {
    out.status = 500;  // answered by the error handler
  });
}

HttpServer::~HttpServer() = default;

int HttpServer::bind(const std::string& host, int port) {
  errno = 0;
  const int bound = port == 0 ? impl_->server.bind_to_any_port(host)
                              : (impl_->server.bind_to_port(host, port) ? port : -1);
  if (bound <= 0)
    throw std::runtime_error("cannot listen on " + host + ":" + std::to_string(port) +
                             (errno ? std::string(": ") + std::strerror(errno) : ""));
  impl_->server.listen_backlog(std::min(impl_->options.limits.max_connections, 4096));
  return bound;
}

void HttpServer::serve() {
  {
    std::lock_guard<std::mutex> lock(impl_->serve_mutex);
    if (impl_->stop_requested) return;
    impl_->serving = true;
  }
  impl_->server.listen_after_bind();
  impl_->serve_returned.store(true);
}

void HttpServer::stop() {
  {
    std::lock_guard<std::mutex> lock(impl_->serve_mutex);
    impl_->stop_requested = true;
    if (!impl_->serving) return;  // serve() has not begun and now never will
  }
  impl_->server.begin_stop();
  // A stop that comes early (a model that fails to load at once) waits for the loop to start.
  while (!impl_->server.is_running() && !impl_->serve_returned.load())
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  impl_->server.stop();
}

ConnectionCounts HttpServer::connections() const { return impl_->table.counts(); }

}  // namespace camdepth::server
