#pragma once
// camdepthd's configuration: one file of `key = value` lines (`#` starts a comment; the
// shipped, commented example is deploy/camdepthd.conf), then command-line flags over it.
#include <string>
#include <vector>

namespace camdepth::server {

struct Config {
  std::string listen_host = "127.0.0.1";
  int listen_port = 8080;                   // 0: any free port (the log line says which)
  std::string model;                        // model file; empty: the shipped model
  std::vector<std::string> devices = {""};  // one worker per entry; "" = the best device
  std::string cache_dir;                    // kernel binaries; empty: the engine's default
  std::string token_file;                   // empty: no authentication
  std::string tls_certificate, tls_key;     // PEM files; both set: HTTPS
  int longest_side = 0;                     // working resolution; 0: the model's default

  long long max_body_bytes = 64ll << 20;
  long long max_pixels = 25'000'000;  // per input image
  int max_side = 16384;
  int queue_depth = 64;     // queued requests before 503
  int max_batch = 4;        // requests of one network size run as one batch
  int batch_wait_ms = 5;    // how long a worker waits for a batch to fill
  int max_in_flight = 4;    // requests decoding, queued, running or encoding at once
  int deadline_ms = 30000;  // per request; a request header may lower it
  // What HTTP clients may hold (server/connections.h, server/http_socket.h).
  int max_connections = 1024;              // open at once; "http_threads" is its former name
  int max_connections_per_client = 0;      // from one address; 0: no limit
  int max_request_rate_per_client = 0;     // requests a second from one address; 0: no limit
  long long max_upload_bytes = 1ll << 30;  // request bodies received or held at once
  int max_header_bytes = 32 << 10;
  int request_timeout_s = 30;  // from a request's first byte to its last
  int idle_timeout_s = 5;      // keep-alive connections between requests
  int retry_after_s = 1;       // in 503 responses
  // zlib level of 16-bit PNG maps (io/png.h): 0 stores them, the fastest; -1: OpenCV's writer.
  int png_level = 0;
};

// Throws std::runtime_error naming the file, line and key on any bad line or value.
Config parse_config(const std::string& text, const std::string& source, Config base = {});
Config load_config(const std::string& path, Config base = {});
// Applies one `key = value` (also used for flags: --listen is key listen).
void set_key(Config& c, const std::string& key, const std::string& value);
// Checks what parsing cannot: the model and token files can be read, limits are coherent.
void check_config(const Config& c);

std::string read_token(const std::string& path);  // the file's first line, trimmed

}  // namespace camdepth::server
