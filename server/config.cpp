#include "server/config.h"

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace camdepth::server {
namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

long long integer(const std::string& key, const std::string& v, long long lo, long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno == ERANGE || n < lo || n > hi)
    throw std::runtime_error(key + " must be an integer in [" + std::to_string(lo) + ", " +
                             std::to_string(hi) + "], got '" + v + "'");
  return n;
}

void set_listen(Config& c, const std::string& v) {
  const size_t colon = v.rfind(':');
  if (colon == std::string::npos || colon == 0)
    throw std::runtime_error("listen must be HOST:PORT, got '" + v + "'");
  c.listen_host = v.substr(0, colon);
  if (c.listen_host.size() > 2 && c.listen_host.front() == '[' && c.listen_host.back() == ']')
    c.listen_host = c.listen_host.substr(1, c.listen_host.size() - 2);
  c.listen_port = static_cast<int>(integer("listen port", v.substr(colon + 1), 0, 65535));
}

std::vector<std::string> split_list(const std::string& v) {
  std::vector<std::string> items;
  std::stringstream s(v);
  for (std::string item; std::getline(s, item, ',');) items.push_back(trim(item));
  if (items.empty()) items.push_back("");
  return items;
}

}  // namespace

void set_key(Config& c, const std::string& key, const std::string& v) {
  if (key == "listen") return set_listen(c, v);
  if (key == "model") return void(c.model = v);
  if (key == "devices" || key == "device") return void(c.devices = split_list(v));
  if (key == "cache_dir") return void(c.cache_dir = v);
  if (key == "token_file") return void(c.token_file = v);
  if (key == "tls_certificate") return void(c.tls_certificate = v);
  if (key == "tls_key") return void(c.tls_key = v);
  if (key == "longest_side") return void(c.longest_side = int(integer(key, v, 0, 16384)));
  if (key == "max_body_bytes") return void(c.max_body_bytes = integer(key, v, 1024, 1ll << 34));
  if (key == "max_pixels") return void(c.max_pixels = integer(key, v, 1, 1ll << 31));
  if (key == "max_side") return void(c.max_side = int(integer(key, v, 1, 1 << 20)));
  if (key == "queue_depth") return void(c.queue_depth = int(integer(key, v, 1, 100000)));
  if (key == "max_batch") return void(c.max_batch = int(integer(key, v, 1, 64)));
  if (key == "max_in_flight") return void(c.max_in_flight = int(integer(key, v, 1, 1024)));
  if (key == "batch_wait_ms") return void(c.batch_wait_ms = int(integer(key, v, 0, 10000)));
  if (key == "deadline_ms") return void(c.deadline_ms = int(integer(key, v, 1, 3600000)));
  if (key == "max_connections" || key == "http_threads")
    return void(c.max_connections = int(integer(key, v, 1, 100000)));
  if (key == "max_connections_per_client")
    return void(c.max_connections_per_client = int(integer(key, v, 0, 100000)));
  if (key == "max_request_rate_per_client")
    return void(c.max_request_rate_per_client = int(integer(key, v, 0, 1000000)));
  if (key == "max_upload_bytes") return void(c.max_upload_bytes = integer(key, v, 1024, 1ll << 40));
  if (key == "max_header_bytes")
    return void(c.max_header_bytes = int(integer(key, v, 1024, 1 << 24)));
  if (key == "request_timeout_s") return void(c.request_timeout_s = int(integer(key, v, 1, 86400)));
  if (key == "idle_timeout_s") return void(c.idle_timeout_s = int(integer(key, v, 1, 86400)));
  if (key == "png_level") return void(c.png_level = int(integer(key, v, -1, 9)));
  if (key == "retry_after_s") return void(c.retry_after_s = int(integer(key, v, 1, 3600)));
  throw std::runtime_error("unknown key '" + key + "'");
}

Config parse_config(const std::string& text, const std::string& source, Config c) {
  std::stringstream in(text);
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    line = trim(line);
    if (line.empty()) continue;
    const size_t eq = line.find('=');
    const std::string where = source + ":" + std::to_string(line_number) + ": ";
    if (eq == std::string::npos) throw std::runtime_error(where + "expected key = value");
    try {
      set_key(c, trim(line.substr(0, eq)), trim(line.substr(eq + 1)));
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(where + e.what());
    }
  }
  return c;
}

Config load_config(const std::string& path, Config base) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the config file");
  std::stringstream s;
  s << in.rdbuf();
  return parse_config(s.str(), path, std::move(base));
}

std::string read_token(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read the token file");
  std::string token;
  std::getline(in, token);
  token = trim(token);
  if (token.empty()) throw std::runtime_error(path + ": the token file is empty");
  return token;
}

void check_config(const Config& c) {
  if (!c.model.empty() && !std::filesystem::is_regular_file(c.model))
    throw std::runtime_error("model " + c.model + ": no such file");
  if (!c.token_file.empty()) read_token(c.token_file);
  if (c.tls_certificate.empty() != c.tls_key.empty())
    throw std::runtime_error("tls_certificate and tls_key go together: give both or neither");
  if (c.max_batch > c.queue_depth)
    throw std::runtime_error("max_batch (" + std::to_string(c.max_batch) +
                             ") is larger than queue_depth (" + std::to_string(c.queue_depth) +
                             ")");
  if (c.max_in_flight < c.max_batch)
    throw std::runtime_error("max_in_flight (" + std::to_string(c.max_in_flight) +
                             ") is smaller than max_batch (" + std::to_string(c.max_batch) +
                             "): no batch could fill");
  if (c.max_body_bytes > c.max_upload_bytes)
    throw std::runtime_error("max_body_bytes (" + std::to_string(c.max_body_bytes) +
                             ") is larger than max_upload_bytes (" +
                             std::to_string(c.max_upload_bytes) + "): no such body could fit");
}

}  // namespace camdepth::server
