// camdepthd's configuration keys: one table gives the file's parsing, the flags' help, the
// printed file and the options the engine, the scheduler and the HTTP server get.
#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

#include "server/config.h"

namespace camdepth::server {
namespace {

// The value a key prints when it is set to something other than its default.
std::string other_value(const ConfigKey& k, const Config& defaults) {
  if (k.name == "listen") return "[::1]:9091";
  if (k.name == "devices") return "0,CPU";
  const std::string now = k.get(defaults);
  if (k.range.empty()) return "/some/" + k.name;
  const long long lo = std::stoll(k.range.substr(0, k.range.find("..")));
  return std::to_string(std::stoll(now) == lo ? lo + 1 : lo);
}

TEST(Config, DefaultsAreTheModulesOwn) {
  const Config c;
  EXPECT_EQ(image_limits(c).max_pixels, Limits{}.max_pixels);
  EXPECT_EQ(image_limits(c).max_side, Limits{}.max_side);
  const SchedulerOptions s = scheduler_options(c), s0;
  EXPECT_EQ(s.queue_depth, s0.queue_depth);
  EXPECT_EQ(s.max_batch, s0.max_batch);
  EXPECT_EQ(s.max_in_flight, s0.max_in_flight);
  EXPECT_EQ(s.batch_wait, s0.batch_wait);
  const HttpOptions h = http_options(c), h0;
  EXPECT_EQ(h.max_body_bytes, h0.max_body_bytes);
  EXPECT_EQ(h.limits.max_connections, h0.limits.max_connections);
  EXPECT_EQ(h.limits.max_per_client, h0.limits.max_per_client);
  EXPECT_EQ(h.limits.max_upload_bytes, h0.limits.max_upload_bytes);
  EXPECT_EQ(h.limits.max_request_rate_per_client, h0.limits.max_request_rate_per_client);
  EXPECT_EQ(h.timeouts.request_s, h0.timeouts.request_s);
  EXPECT_EQ(h.timeouts.idle_s, h0.timeouts.idle_s);
  EXPECT_EQ(h.timeouts.max_header_bytes, h0.timeouts.max_header_bytes);
  EXPECT_EQ(h.timeouts.retry_after_s, h0.timeouts.retry_after_s);
}

TEST(Config, TheOptionsCarryWhatIsSet) {
  const Config c = parse_config(
      "max_pixels = 1000\nmax_side = 77\nqueue_depth = 9\nmax_batch = 3\nmax_in_flight = 5\n"
      "batch_wait_ms = 12\nmax_body_bytes = 4096\nmax_connections = 7\n"
      "max_connections_per_client = 2\nmax_upload_bytes = 8192\nmax_request_rate_per_client = 4\n"
      "request_timeout_s = 11\nidle_timeout_s = 3\nmax_header_bytes = 2048\nretry_after_s = 6\n"
      "tls_certificate = c.pem\ntls_key = k.pem\n",
      "test.conf");
  EXPECT_EQ(image_limits(c).max_pixels, 1000);
  EXPECT_EQ(image_limits(c).max_side, 77);
  const SchedulerOptions s = scheduler_options(c);
  EXPECT_EQ(s.queue_depth, 9);
  EXPECT_EQ(s.max_batch, 3);
  EXPECT_EQ(s.max_in_flight, 5);
  EXPECT_EQ(s.batch_wait.count(), 12);
  const HttpOptions h = http_options(c);
  EXPECT_EQ(h.max_body_bytes, 4096);
  EXPECT_EQ(h.limits.max_connections, 7);
  EXPECT_EQ(h.limits.max_per_client, 2);
  EXPECT_EQ(h.limits.max_upload_bytes, 8192);
  EXPECT_EQ(h.limits.max_request_rate_per_client, 4);
  EXPECT_EQ(h.timeouts.request_s, 11);
  EXPECT_EQ(h.timeouts.idle_s, 3);
  EXPECT_EQ(h.timeouts.max_header_bytes, 2048);
  EXPECT_EQ(h.timeouts.retry_after_s, 6);
  EXPECT_EQ(h.tls_certificate, "c.pem");
  EXPECT_EQ(h.tls_key, "k.pem");
}

// Every key: printed with its help, read back, and a change to it shows in the printed file.
TEST(Config, ThePrintedFileReadsBackToTheSameConfiguration) {
  const Config defaults;
  const std::string printed = config_file_text(defaults);
  EXPECT_EQ(config_file_text(parse_config(printed, "printed.conf")), printed);
  std::set<std::string> names;
  for (const ConfigKey& k : config_keys()) {
    SCOPED_TRACE(k.name);
    EXPECT_TRUE(names.insert(k.name).second) << "declared twice";
    EXPECT_FALSE(k.help.empty());
    const std::string value = k.get(defaults);
    const std::string line = k.name + (value.empty() ? " =" : " = " + value);
    EXPECT_NE(printed.find("\n" + line + "\n"), std::string::npos) << line;
    Config changed = defaults;
    set_key(changed, k.name, other_value(k, defaults));
    const std::string text = config_file_text(changed);
    EXPECT_NE(text, printed) << "the key changes nothing that is printed";
    EXPECT_EQ(config_file_text(parse_config(text, "changed.conf")), text);
  }
  const Config c = parse_config("listen = [::1]:9091\ndevices = 0, CPU\n", "x.conf");
  EXPECT_EQ(c.listen_host, "::1");
  EXPECT_EQ(c.listen_port, 9091);
  EXPECT_EQ(c.devices, (std::vector<std::string>{"0", "CPU"}));
}

TEST(Config, IntegersOutsideTheirRangeAreRefusedByName) {
  for (const ConfigKey& k : config_keys()) {
    if (k.range.empty()) continue;
    SCOPED_TRACE(k.name);
    const size_t dots = k.range.find("..");
    const long long lo = std::stoll(k.range.substr(0, dots));
    const long long hi = std::stoll(k.range.substr(dots + 2));
    Config c;
    EXPECT_NO_THROW(set_key(c, k.name, std::to_string(lo)));
    EXPECT_NO_THROW(set_key(c, k.name, std::to_string(hi)));
    for (const std::string& bad :
         std::vector<std::string>{std::to_string(lo - 1), std::to_string(hi) + "0", "1.5", "x"}) {
      try {
        set_key(c, k.name, bad);
        ADD_FAILURE() << bad << " was taken";
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(k.name), std::string::npos) << e.what();
      }
    }
  }
}

TEST(Config, FormerNamesAreReadAndBadLinesNameTheirLine) {
  const Config c = parse_config("# old names\nhttp_threads = 12\ndevice = 1\n", "old.conf");
  EXPECT_EQ(c.max_connections, 12);
  EXPECT_EQ(c.devices, std::vector<std::string>{"1"});
  try {
    parse_config("queue_depth = 4\n\nqueue_dpeth = 4\n", "typo.conf");
    FAIL() << "an unknown key was taken";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "typo.conf:3: unknown key 'queue_dpeth'");
  }
  EXPECT_THROW(parse_config("listen 8080\n", "x.conf"), std::runtime_error);
  EXPECT_THROW(parse_config("listen = 8080\n", "x.conf"), std::runtime_error);
  EXPECT_THROW(parse_config("listen = host:99999\n", "x.conf"), std::runtime_error);
}

const ConfigKey& key_named(const std::string& name) {
  for (const ConfigKey& k : config_keys())
    if (k.name == name) return k;
  throw std::runtime_error("no key " + name);
}

TEST(Config, AFlagsHelpEndsWithItsRangeAndDefault) {
  const std::string queue = config_flag_help(key_named("queue_depth"));
  EXPECT_EQ(queue.substr(queue.rfind(" (")), " (1..100000, default 64)") << queue;
  const std::string listen = config_flag_help(key_named("listen"));
  EXPECT_EQ(listen.substr(listen.rfind(" (")), " (default 127.0.0.1:8080)") << listen;
  for (const ConfigKey& k : config_keys())
    EXPECT_EQ(config_flag_help(k).rfind(k.help, 0), 0u) << k.name;
}

}  // namespace
}  // namespace camdepth::server
