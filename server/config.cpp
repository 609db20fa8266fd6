#include "server/config.h"

#include <algorithm>
#include <cctype>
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

// Keys of each kind: where the value lives, and its range.
template <typename T>
ConfigKey integer_key(std::string name, T Config::*field, long long lo, long long hi,
                      std::string help, std::string section = "") {
  ConfigKey k;
  k.name = std::move(name);
  k.section = std::move(section);
  k.help = std::move(help);
  k.values = "N";
  k.range = std::to_string(lo) + ".." + std::to_string(hi);
  const std::string key = k.name;
  k.set = [=](Config& c, const std::string& v) {
    c.*field = static_cast<T>(integer(key, v, lo, hi));
  };
  k.get = [=](const Config& c) { return std::to_string(c.*field); };
  return k;
}

ConfigKey text_key(std::string name, std::string Config::*field, std::string values,
                   std::string help, std::string section = "") {
  ConfigKey k;
  k.name = std::move(name);
  k.section = std::move(section);
  k.help = std::move(help);
  k.values = std::move(values);
  k.set = [=](Config& c, const std::string& v) { c.*field = v; };
  k.get = [=](const Config& c) { return c.*field; };
  return k;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ",") + item;
  return out;
}

std::vector<ConfigKey> make_keys() {
  std::vector<ConfigKey> keys;
  ConfigKey listen;
  listen.name = "listen";
  listen.section = "Where it listens, what it runs, who may call it.";
  listen.help =
      "address and port; 127.0.0.1 serves this machine only, 0.0.0.0 every interface (then set "
      "token_file); port 0 picks a free port and logs it";
  listen.values = "HOST:PORT";
  listen.set = set_listen;
  listen.get = [](const Config& c) {
    const bool v6 = c.listen_host.find(':') != std::string::npos;
    return (v6 ? "[" + c.listen_host + "]" : c.listen_host) + ":" + std::to_string(c.listen_port);
  };
  keys.push_back(listen);
  keys.push_back(text_key("model", &Config::model, "FILE",
                          "the model file (safetensors); empty: the shipped model"));
  ConfigKey devices;
  devices.name = "devices";
  devices.former_name = "device";
  devices.help =
      "OpenCL devices, comma-separated, one worker each: an index from `camdepth devices`, a "
      "substring of a device name, or empty for the best device (a GPU before the CPU)";
  devices.values = "D[,D...]";
  devices.set = [](Config& c, const std::string& v) { c.devices = split_list(v); };
  devices.get = [](const Config& c) { return join(c.devices); };
  keys.push_back(devices);
  keys.push_back(text_key("cache_dir", &Config::cache_dir, "DIR",
                          "compiled OpenCL kernels between runs; empty: $XDG_CACHE_HOME/camdepth "
                          "or ~/.cache/camdepth"));
  keys.push_back(text_key("token_file", &Config::token_file, "FILE",
                          "its first line is the bearer token every endpoint but the health "
                          "probes and /metrics needs; empty: no authentication"));
  keys.push_back(text_key("tls_certificate", &Config::tls_certificate, "PEM_FILE",
                          "HTTPS (TLS 1.2 and newer) with this certificate chain and tls_key; "
                          "empty: plain HTTP"));
  keys.push_back(text_key("tls_key", &Config::tls_key, "PEM_FILE",
                          "the private key of tls_certificate: both or neither"));
  keys.push_back(integer_key("longest_side", &Config::longest_side, 0, 16384,
                             "the side images are resized to before the network; 0: the model's "
                             "default (320 for the shipped model)"));
  keys.push_back(integer_key("max_body_bytes", &Config::max_body_bytes, 1024, 1ll << 34,
                             "the largest request body; larger ones get 413",
                             "Limits of a request: over them it gets 413."));
  keys.push_back(integer_key("max_pixels", &Config::max_pixels, 1, 1ll << 31,
                             "the most pixels an input image may declare"));
  keys.push_back(integer_key("max_side", &Config::max_side, 1, 1 << 20,
                             "the longest side an input image may declare"));
  keys.push_back(integer_key(
      "queue_depth", &Config::queue_depth, 1, 100000,
      "requests waiting for a worker before new ones get 503 with Retry-After",
      "Queue and batches. About 15 MB per request in flight at 640x480 with the default outputs."));
  keys.push_back(integer_key("max_batch", &Config::max_batch, 1, 64,
                             "requests of one network size run as one batch of at most this"));
  keys.push_back(integer_key("batch_wait_ms", &Config::batch_wait_ms, 0, 10000,
                             "how long a worker waits for a batch to fill"));
  keys.push_back(integer_key("max_in_flight", &Config::max_in_flight, 1, 1024,
                             "requests decoding, queued, running or encoding at once (at least "
                             "max_batch); the others wait within their deadline, holding only "
                             "their upload"));
  keys.push_back(integer_key("deadline_ms", &Config::deadline_ms, 1, 3600000,
                             "a request not answered within this gets 504; the X-Deadline-Ms "
                             "header may lower it"));
  keys.push_back(integer_key("retry_after_s", &Config::retry_after_s, 1, 3600,
                             "the Retry-After of 503 and 429 responses"));
  keys.push_back(integer_key("png_level", &Config::png_level, -1, 9,
                             "the zlib level of 16-bit PNG maps: 0 stores them (about 1 ms a map "
                             "instead of 6-18 ms, 1.4 times larger), -1 uses OpenCV's writer",
                             "What the answers look like."));
  ConfigKey connections =
      integer_key("max_connections", &Config::max_connections, 1, 100000,
                  "connections open at once; beyond it a new one gets 503 and is closed",
                  "What HTTP clients may hold.");
  connections.former_name = "http_threads";
  keys.push_back(connections);
  keys.push_back(integer_key("max_connections_per_client", &Config::max_connections_per_client, 0,
                             100000, "connections open at once from one address; 0: no limit"));
  keys.push_back(integer_key("max_request_rate_per_client", &Config::max_request_rate_per_client, 0,
                             1000000,
                             "requests a second from one address (bursts of as many), beyond "
                             "which 429; the health probes are exempt; 0: no limit"));
  keys.push_back(integer_key("request_timeout_s", &Config::request_timeout_s, 1, 86400,
                             "a request must arrive whole, headers and body, within this of its "
                             "first byte, or 408"));
  keys.push_back(integer_key("idle_timeout_s", &Config::idle_timeout_s, 1, 86400,
                             "a keep-alive connection is closed after this without a request"));
  keys.push_back(integer_key("max_header_bytes", &Config::max_header_bytes, 1024, 1 << 24,
                             "the most bytes of request headers"));
  keys.push_back(integer_key("max_upload_bytes", &Config::max_upload_bytes, 1024, 1ll << 40,
                             "request bodies being received or held, in all; beyond it a "
                             "request waits for room within its request_timeout_s, then 503"));
  return keys;
}

const ConfigKey* find_key(const std::string& name) {
  for (const ConfigKey& k : config_keys())
    if (name == k.name || (!k.former_name.empty() && name == k.former_name)) return &k;
  return nullptr;
}

// text wrapped at 96 columns, each line starting with prefix and a space.
std::string wrap(const std::string& text, const std::string& prefix) {
  std::string out, line = prefix;
  std::stringstream words(text);
  for (std::string w; words >> w;) {
    if (line.size() + 1 + w.size() > 96 && line.size() > prefix.size()) {
      out += line + "\n";
      line = prefix;
    }
    line += " " + w;
  }
  return out + line + "\n";
}

}  // namespace

const std::vector<ConfigKey>& config_keys() {
  static const std::vector<ConfigKey> keys = make_keys();
  return keys;
}

std::string flag_of(const std::string& key) {
  std::string flag = "--" + key;
  std::replace(flag.begin(), flag.end(), '_', '-');
  return flag;
}

void set_key(Config& c, const std::string& key, const std::string& v) {
  const ConfigKey* k = find_key(key);
  if (!k) throw std::runtime_error("unknown key '" + key + "'");
  k->set(c, v);
}

std::string config_file_text(const Config& c) {
  std::string out =
      "# camdepthd configuration: one `key = value` per line; `#` starts a comment. Every key "
      "is\n# also a command-line flag (--queue-depth 32 sets queue_depth) and flags win over "
      "this file.\n# Check a file with: camdepthd --config FILE --check-config\n";
  for (const ConfigKey& k : config_keys()) {
    if (!k.section.empty()) out += "\n" + wrap(k.section, "#");
    std::string help = k.help + " (" + (k.range.empty() ? k.values : k.range) + ").";
    help[0] = char(std::toupper(static_cast<unsigned char>(help[0])));
    const std::string value = k.get(c);
    out += "\n" + wrap(help, "#") + k.name + (value.empty() ? " =" : " = " + value) + "\n";
  }
  return out;
}

std::string config_flag_help(const ConfigKey& k) {
  const std::string value = k.get(Config{});
  return k.help + " (" + (k.range.empty() ? "" : k.range + ", ") + "default " +
         (value.empty() ? "empty" : value) + ")";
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

Limits image_limits(const Config& c) {
  Limits l;
  l.max_pixels = c.max_pixels;
  l.max_side = c.max_side;
  return l;
}

SchedulerOptions scheduler_options(const Config& c) {
  SchedulerOptions o;
  o.queue_depth = c.queue_depth;
  o.max_batch = c.max_batch;
  o.max_in_flight = c.max_in_flight;
  o.batch_wait = std::chrono::milliseconds(c.batch_wait_ms);
  return o;
}

HttpOptions http_options(const Config& c) {
  HttpOptions o;
  o.max_body_bytes = c.max_body_bytes;
  o.limits.max_upload_bytes = c.max_upload_bytes;
  o.limits.max_connections = c.max_connections;
  o.limits.max_per_client = c.max_connections_per_client;
  o.limits.max_request_rate_per_client = c.max_request_rate_per_client;
  o.timeouts.max_header_bytes = c.max_header_bytes;
  o.timeouts.request_s = c.request_timeout_s;
  o.timeouts.idle_s = c.idle_timeout_s;
  o.timeouts.retry_after_s = c.retry_after_s;
  o.tls_certificate = c.tls_certificate;
  o.tls_key = c.tls_key;
  return o;
}

}  // namespace camdepth::server
