#pragma once
// camdepthd's configuration: one file of `key = value` lines (`#` starts a comment; the
// shipped, commented example deploy/camdepthd.conf is written by `camdepthd --print-config`),
// then command-line flags over it. Every key is declared once, in config.cpp's table: the
// file's parsing, the flags, --help, --print-config and the option structs of the engine,
// the scheduler and the HTTP server all come from it.
#include <functional>
#include <string>
#include <vector>

#include "engine/camera.h"
#include "server/http.h"
#include "server/scheduler.h"

namespace camdepth::server {

// The defaults of values another module also uses are that module's, so the two cannot
// disagree.
struct Config {
  std::string listen_host = "127.0.0.1";
  int listen_port = 8080;                   // 0: any free port (the log line says which)
  std::string model;                        // model file; empty: the shipped model
  std::vector<std::string> devices = {""};  // one worker per entry; "" = the best device
  std::string cache_dir;                    // kernel binaries; empty: the engine's default
  std::string token_file;                   // empty: no authentication
  std::string tls_certificate, tls_key;     // PEM files; both set: HTTPS
  int longest_side = 0;                     // working resolution; 0: the model's default

  long long max_body_bytes = HttpOptions{}.max_body_bytes;
  long long max_pixels = Limits{}.max_pixels;  // per input image
  int max_side = Limits{}.max_side;
  int queue_depth = SchedulerOptions{}.queue_depth;  // queued requests before 503
  int max_batch = SchedulerOptions{}.max_batch;      // one network size's requests as a batch
  int batch_wait_ms = int(SchedulerOptions{}.batch_wait.count());
  int max_in_flight = SchedulerOptions{}.max_in_flight;
  int deadline_ms = 30000;  // per request; a request header may lower it
  // What HTTP clients may hold (server/connections.h, server/http_socket.h).
  int max_connections = ConnectionLimits{}.max_connections;
  int max_connections_per_client = ConnectionLimits{}.max_per_client;
  int max_request_rate_per_client = int(ConnectionLimits{}.max_request_rate_per_client);
  long long max_upload_bytes = ConnectionLimits{}.max_upload_bytes;
  int max_header_bytes = SocketTimeouts{}.max_header_bytes;
  int request_timeout_s = SocketTimeouts{}.request_s;
  int idle_timeout_s = SocketTimeouts{}.idle_s;
  int retry_after_s = SocketTimeouts{}.retry_after_s;
  // zlib level of 16-bit PNG maps (io/png.h): 0 stores them, the fastest; -1: OpenCV's writer.
  int png_level = 0;
};

// One key of the file (and flag --name, with '-' for '_'): its section heading when it opens
// one, its one line of help, the values it takes, how to set and print it.
struct ConfigKey {
  std::string name;
  std::string former_name;  // still read; "" if none
  std::string section;      // a heading printed before this key; "" to continue the last
  std::string help;
  std::string values;  // what the flag takes: N, FILE, DIR, HOST:PORT, ...
  std::string range;   // of an integer: "1..64"
  std::function<void(Config&, const std::string&)> set;
  std::function<std::string(const Config&)> get;
};
const std::vector<ConfigKey>& config_keys();
// The flag of a key: --queue-depth for queue_depth.
std::string flag_of(const std::string& key);

// Throws std::runtime_error naming the file, line and key on any bad line or value.
Config parse_config(const std::string& text, const std::string& source, Config base = {});
Config load_config(const std::string& path, Config base = {});
// Applies one `key = value` (also used for flags: --listen is key listen).
void set_key(Config& c, const std::string& key, const std::string& value);
// The file that gives c: every key, each with its help as a comment. parse_config reads it
// back to c.
std::string config_file_text(const Config& c);
// A key's line of help with its range and default, for its flag's --help and man page.
std::string config_flag_help(const ConfigKey& k);
// Checks what parsing cannot: the model and token files can be read, limits are coherent.
void check_config(const Config& c);

// What the engine, the scheduler and the HTTP server are given.
Limits image_limits(const Config& c);
SchedulerOptions scheduler_options(const Config& c);
HttpOptions http_options(const Config& c);

std::string read_token(const std::string& path);  // the file's first line, trimmed

}  // namespace camdepth::server
