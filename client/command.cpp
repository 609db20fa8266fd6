#include "client/command.h"

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace camdepth::cli {
namespace {

std::string read_token_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UsageError(path + ": cannot read the token file");
  std::string token;
  std::getline(in, token);
  while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back()))) token.pop_back();
  return token;
}

}  // namespace

// Every command talks to a server; these say which and how.
std::vector<Option> connection_options(bool with_token) {
  std::vector<Option> o = {
      {"server", "URL",
       "the server: http://HOST[:PORT], or https://HOST[:PORT] for TLS ($CAMDEPTH_SERVER, else "
       "http://127.0.0.1:8080)"},
      {"ca-file", "PEM", "trust these CA certificates for https (the system's)"},
      {"timeout", "S", "seconds to wait for the server"}};
  if (with_token) o.push_back({"token-file", "FILE", "the bearer token's file (its first line)"});
  return o;
}

std::vector<Option> request_options() {
  std::vector<Option> o = intrinsics_options();
  o.push_back({"camera-info", "FILE",
               "the camera's calibration (ROS camera_info YAML or JSON) instead of --f/--cx/--cy; "
               "scaled to an image that is the calibrated size resized, refused for any other "
               "size"});
  o.push_back({"outputs", "NAME,...",
               "what to ask for: inverse_depth, depth, confidence, normals, points, preview (the "
               "server's default)"});
  o.push_back({"format", "FORMAT", "the maps' format (exr)", false, false, {"exr", "png"}});
  o.push_back({"deadline-ms", "MS",
               "each request's deadline in milliseconds, 1..3600000 (lowers the server's)"});
  return o;
}

PredictOptions predict_options(const Args& a) {
  PredictOptions options;
  options.format = a.get("format", "exr");
  if (a.has("outputs")) {
    std::stringstream list(a.get("outputs"));
    for (std::string n; std::getline(list, n, ',');) options.outputs.push_back(n);
  }
  if (a.has("deadline-ms")) options.deadline_ms = a.integer("deadline-ms", 1, 3600000);
  return options;
}

std::unique_ptr<Client> connect(const Args& a) {
  ClientOptions o;
  const char* env = std::getenv("CAMDEPTH_SERVER");
  o.url = a.get("server", env && *env ? env : o.url);
  if (a.has("token-file")) o.token = read_token_file(a.get("token-file"));
  if (a.has("ca-file")) o.ca_file = a.get("ca-file");
  if (a.has("timeout")) o.timeout_s = a.number("timeout");
  std::unique_ptr<Client> c;
  const Status s = Client::Create(o, &c);
  if (!s.ok()) throw UsageError(s.message());
  return c;
}

int status_exit(const Status& s) { return s.http_status == 0 ? kNoConnection : kServerError; }

CalibratedCamera camera(const Args& a) {
  if (a.has("camera-info")) {
    if (a.has("f") || a.has("fx") || a.has("cx"))
      throw UsageError("give --camera-info or --f/--cx/--cy, not both");
    try {
      return read_camera_info(a.get("camera-info"));
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());
    }
  }
  const auto [fx, fy, cx, cy] = a.intrinsics();
  return {{fx, fy, cx, cy}, 0, 0};
}

bool write_outputs(const PredictResult& r, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return false;
  for (const auto& [name, file] : r.outputs) {
    std::ofstream out(dir / (name + "." + file.format), std::ios::binary);
    out.write(file.bytes.data(), static_cast<std::streamsize>(file.bytes.size()));
    if (!out) return false;
  }
  return true;
}

}  // namespace camdepth::cli
