#include "client/client.h"

#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <thread>

#include "engine/error.h"
#include "io/outputs.h"
#include "proto/wire.h"

namespace camdepth {
namespace {

using nlohmann::json;

Status transport_failure(httplib::Error e) {
  Status s;
  s.http_status = 0;
  s.title = "no response";
  s.detail = httplib::to_string(e);
  return s;
}

Status from_response(const httplib::Response& r) {
  Status s;
  s.http_status = r.status;
  if (s.ok()) return s;
  s.title = "HTTP " + std::to_string(r.status);
  try {
    const json p = json::parse(r.body);
    s.title = p.value("title", s.title);
    s.detail = p.value("detail", "");
    s.type = p.value("type", "");
  } catch (const json::exception&) {
    s.detail = r.body.substr(0, 200);
  }
  return s;
}

Status invalid_response(const std::string& detail) {
  Status s;
  s.http_status = 502;
  s.title = "invalid response";
  s.detail = detail;
  return s;
}

}  // namespace

std::string Status::message() const {
  if (ok()) return "ok";
  if (http_status == 0) return "no response from the server: " + detail;
  return std::to_string(http_status) + " " + title + (detail.empty() ? "" : ": " + detail);
}

struct Client::Impl {
  ClientOptions options;
  std::string scheme_host_port;

  httplib::Client connect() const {
    httplib::Client c(scheme_host_port);
    const auto seconds = [](double s) {
      return std::chrono::microseconds(static_cast<int64_t>(s * 1e6));
    };
    c.set_connection_timeout(seconds(options.connect_timeout_s));
    c.set_read_timeout(seconds(options.timeout_s));
    c.set_write_timeout(seconds(options.timeout_s));
    if (!options.token.empty()) c.set_bearer_token_auth(options.token.c_str());
    if (!options.ca_file.empty()) c.set_ca_cert_path(options.ca_file.c_str());
    return c;
  }

  // A read that failed before the read timeout: the server closed the connection before the
  // answer's end, as a daemon killed while writing one does (behind a load balancer too, which
  // has relayed the headers and cannot resend the request). A read that timed out is not asked
  // again: the server is slow, and another request would only add to its load.
  bool answer_was_cut(httplib::Error e, std::chrono::steady_clock::duration took) const {
    return e == httplib::Error::Read &&
           std::chrono::duration<double>(took).count() < 0.9 * options.timeout_s;
  }

  // Retries a 503 (after Retry-After or the backoff), a failed connection and an answer cut
  // off: only for requests without side effects, which every request of this client is.
  template <class Send>
  Status with_retries(const Send& send, httplib::Response* out) const {
    double backoff = options.backoff_s;
    for (int attempt = 0;; ++attempt) {
      httplib::Client c = connect();
      const auto start = std::chrono::steady_clock::now();
      httplib::Result r = send(c);
      const bool last = attempt >= options.retries;
      if (!r) {
        const bool retried = r.error() == httplib::Error::Connection ||
                             answer_was_cut(r.error(), std::chrono::steady_clock::now() - start);
        if (last || !retried) return transport_failure(r.error());
      } else if (r->status != 503 || last) {
        *out = *r;
        return from_response(*r);
      }
      double wait = backoff;
      if (r && r->has_header("Retry-After"))
        wait = std::max(wait, std::atof(r->get_header_value("Retry-After").c_str()));
      std::this_thread::sleep_for(std::chrono::duration<double>(wait));
      backoff *= 2;
    }
  }
};

// "http[s]://HOST[:PORT][/]" or "HOST[:PORT]" to "http[s]://HOST:PORT"; empty when malformed.
std::string normalized_url(std::string url) {
  std::string scheme = "http://", port = "80";
  if (url.rfind("https://", 0) == 0) {
    scheme = "https://";
    port = "443";
  }
  if (url.rfind(scheme, 0) == 0) url = url.substr(scheme.size());
  if (!url.empty() && url.back() == '/') url.pop_back();
  if (url.empty() || url.find_first_of("/?#@ ") != std::string::npos) return "";
  std::string host = url;
  const size_t colon = url.rfind(':');
  const bool bracketed = url.front() == '[';
  if (colon != std::string::npos && (!bracketed || url[colon - 1] == ']')) {
    host = url.substr(0, colon);
    port = url.substr(colon + 1);
  }
  if (host.empty() || port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), ::isdigit) || std::stoi(port) > 65535)
    return "";
  if (host.find(':') != std::string::npos && !bracketed) return "";  // IPv6 needs [brackets]
  return scheme + host + ":" + port;
}

Status Client::Create(const ClientOptions& options, std::unique_ptr<Client>* client) {
  const std::string url = normalized_url(options.url);
  if (url.empty()) {
    Status s;
    s.http_status = 400;
    s.title = "invalid server URL";
    s.detail = "expected http[s]://HOST[:PORT], got '" + options.url + "'";
    return s;
  }
  std::unique_ptr<Client> c(new Client());
  c->impl_ = std::make_unique<Impl>();
  c->impl_->options = options;
  c->impl_->scheme_host_port = url;
  *client = std::move(c);
  return {};
}

Client::~Client() = default;

Status Client::predict(const cv::Mat& rgb, const CameraIntrinsics& k, const PredictOptions& options,
                       PredictResult* result) const {
  if (rgb.empty() || rgb.type() != CV_8UC3) {
    Status s;
    s.http_status = 400;
    s.title = "invalid image";
    s.detail = "predict takes a non-empty CV_8UC3 RGB image";
    return s;
  }
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uchar> png;
  cv::imencode(".png", bgr, png, {cv::IMWRITE_PNG_COMPRESSION, 1});
  return predict_file(std::string(png.begin(), png.end()), k, options, result);
}

Status Client::predict_file(const std::string& encoded, const CameraIntrinsics& k,
                            const PredictOptions& options, PredictResult* result) const {
  auto number = [](double v) {
    std::ostringstream s;
    s.precision(17);
    s << v;
    return s.str();
  };
  httplib::MultipartFormDataItems form = {
      {"image", encoded, "image", "application/octet-stream"},
      {"fx", number(k.fx), "", ""},
      {"fy", number(k.fy), "", ""},
      {"cx", number(k.cx), "", ""},
      {"cy", number(k.cy), "", ""},
      {"format", options.format, "", ""},
  };
  if (!options.outputs.empty()) {
    std::string list;
    for (const std::string& o : options.outputs) list += (list.empty() ? "" : ",") + o;
    form.push_back({"outputs", list, "", ""});
  }
  httplib::Headers headers = {{"Accept", "application/json"}};
  if (options.deadline_ms > 0)
    headers.emplace(proto::kDeadlineHeader, std::to_string(options.deadline_ms));
  if (!options.request_id.empty()) headers.emplace("X-Request-Id", options.request_id);
  httplib::Response r;
  Status s = impl_->with_retries(
      [&](httplib::Client& c) { return c.Post("/v1/predict", headers, form); }, &r);
  if (!s.ok()) return s;

  PredictResult out;
  try {
    std::string text = std::move(r.body);
    const std::vector<std::string> data = proto::lift_data_members(text);
    const json j = json::parse(text);
    out.request_id = j.at("request_id").get<std::string>();
    out.model_id = j.at("model").at("id").get<std::string>();
    out.model_version = j.at("model").at("version").get<std::string>();
    out.device = j.at("device").get<std::string>();
    const json& nk = j.at("intrinsics").at("network");
    out.network_intrinsics = {nk.at("fx").get<double>(), nk.at("fy").get<double>(),
                              nk.at("cx").get<double>(), nk.at("cy").get<double>()};
    out.batch_size = j.at("batch_size").get<int>();
    out.queue_seconds = j.at("timings").at("queue_seconds").get<double>();
    out.inference_seconds = j.at("timings").at("inference_seconds").get<double>();
    out.total_seconds = j.at("timings").at("total_seconds").get<double>();
    for (const auto& [name, o] : j.at("outputs").items()) {
      OutputFile f;
      f.format = o.at("format").get<std::string>();
      f.media_type = o.at("media_type").get<std::string>();
      f.unit = o.at("unit").get<std::string>();
      f.scale = o.at("scale").get<double>();
      f.width = o.at("width").get<int>();
      f.height = o.at("height").get<int>();
      const std::string ref = o.at("data").get<std::string>();
      const bool is_ref = ref.size() > 1 && ref.size() < 8 && ref[0] == '#' &&
                          std::all_of(ref.begin() + 1, ref.end(), ::isdigit);
      const size_t k = is_ref ? std::stoul(ref.substr(1)) : data.size();
      if (k >= data.size()) return invalid_response(name + " has no data");
      const auto bytes = proto::base64_decode(data[k]);
      if (!bytes) return invalid_response(name + " is not valid base64");
      f.bytes = *bytes;
      const auto kind = io::parse_output(name);
      if (!kind) return invalid_response("unknown output " + name);
      if (*kind != io::Output::kPoints) f.values = io::decode(*kind, f.format, f.bytes);
      out.outputs[name] = std::move(f);
    }
  } catch (const json::exception& e) {
    return invalid_response(std::string("unexpected JSON: ") + e.what());
  } catch (const Error& e) {
    return invalid_response(e.what());
  }
  *result = std::move(out);
  return s;
}

Status Client::health(Health* health) const {
  Health h;
  httplib::Client c = impl_->connect();
  const httplib::Result live = c.Get("/v1/health/live");
  if (!live) return transport_failure(live.error());
  h.live = live->status == 200;
  const httplib::Result ready = c.Get("/v1/health/ready");
  if (!ready) return transport_failure(ready.error());
  h.ready = ready->status == 200;
  *health = h;
  return {};
}

Status Client::model(std::string* text) const {
  httplib::Response r;
  const Status s = impl_->with_retries([](httplib::Client& c) { return c.Get("/v1/model"); }, &r);
  if (s.ok()) *text = r.body;
  return s;
}

}  // namespace camdepth
