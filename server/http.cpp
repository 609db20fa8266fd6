#include "server/http.h"

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "proto/wire.h"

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
    {413, "Content Too Large", "too-large"},
    {414, "URI Too Long", "uri-too-long"},
};

HttplibError httplib_error(int status) {
  for (const HttplibError& e : kHttplibErrors)
    if (e.status == status) return e;
  if (status >= 500) return {status, "Internal Server Error", "internal"};
  return {status, "Bad Request", "malformed-request"};
}

HttpRequest convert(const httplib::Request& r, const std::string& id) {
  HttpRequest req;
  req.id = id;
  req.method = r.method;
  req.path = r.path;
  for (const auto& [k, v] : r.headers) req.headers[lower(k)] = v;
  req.body = r.body;
  for (const auto& [name, file] : r.files) {
    if (req.parts.count(name)) {
      req.duplicate_parts.emplace(name, file.content);
      continue;
    }
    req.parts[name] = FormPart{file.content, file.filename, file.content_type};
  }
  return req;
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
  httplib::Server server;
  std::vector<Route> routes;
  RequestObserver observer;
  std::atomic<uint64_t> next_id{1};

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

  void handle(const Route& route, const httplib::Request& r, httplib::Response& out) {
    const auto start = std::chrono::steady_clock::now();
    const HttpRequest req = convert(r, request_id(r));
    HttpResponse res = dispatch(route, req);
    res.headers["X-Request-Id"] = req.id;
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    log(req, res, seconds);
    if (observer) observer(route.name, res.status, seconds);
    apply(std::move(res), out);
  }

  // Errors httplib answers itself (no route, body too large, malformed framing) get a problem
  // body too; responses a handler already filled are left alone.
  httplib::Server::HandlerResponse on_error(const httplib::Request& r, httplib::Response& out) {
    if (!out.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const std::string id = request_id(r);
    std::string detail = "no route for " + r.method + " " + r.path;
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
    : impl_(std::make_unique<Impl>()) {
  impl_->routes = std::move(routes);
  impl_->observer = std::move(observer);
  httplib::Server& s = impl_->server;
  s.set_payload_max_length(static_cast<size_t>(options.max_body_bytes));
  s.set_read_timeout(options.read_timeout_s);
  s.set_write_timeout(options.write_timeout_s);
  s.set_keep_alive_timeout(2);
  const int threads = options.threads;
  s.new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<size_t>(threads)); };
  for (const Route& route : impl_->routes) {
    const std::string pattern = route.path;  // literal paths: no regex characters in them
    auto handler = [this, &route](const httplib::Request& r, httplib::Response& out) {
      impl_->handle(route, r, out);
    };
    if (route.method == "GET") s.Get(pattern, handler);
    if (route.method == "POST") s.Post(pattern, handler);
  }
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
  if (port == 0) {
    const int bound = impl_->server.bind_to_any_port(host);
    if (bound <= 0) throw std::runtime_error("cannot listen on " + host + ":0");
    return bound;
  }
  if (!impl_->server.bind_to_port(host, port))
    throw std::runtime_error("cannot listen on " + host + ":" + std::to_string(port));
  return port;
}

void HttpServer::serve() { impl_->server.listen_after_bind(); }

void HttpServer::stop() { impl_->server.stop(); }

}  // namespace camdepth::server
