// camdepthd: the depth service. Loads the model on each configured OpenCL device, serves
// proto/openapi.yaml over HTTP, and runs as a systemd notify service (READY after warm-up,
// watchdog, STOPPING on SIGTERM). Exit codes: 0 clean shutdown or valid config, 1 runtime
// failure (device, model, socket), 2 bad command line or config.
#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include "cli/command_line.h"
#include "engine/engine.h"
#include "engine/error.h"
#include "engine/model.h"
#include "server/config.h"
#include "server/heap.h"
#include "server/http.h"
#include "server/http_socket.h"
#include "server/scheduler.h"
#include "server/service.h"
#include "server/systemd.h"

namespace camdepth::server {
namespace {

struct CommandLine {
  Config config;
  bool check_only = false;
  bool print_only = false;
};

// The config file, then the flags over it.
CommandLine command_line(const cli::Args& a) {
  CommandLine cl;
  cl.check_only = a.flag("check-config");
  cl.print_only = a.flag("print-config");
  if (cl.check_only && cl.print_only)
    throw cli::UsageError("give --check-config or --print-config, not both");
  if (a.has("config")) cl.config = load_config(a.get("config"));
  for (const ConfigKey& k : config_keys())
    for (const std::string& name : {k.former_name, k.name}) {
      if (name.empty() || !a.has(flag_of(name).substr(2))) continue;
      try {
        set_key(cl.config, name, a.get(flag_of(name).substr(2)));
      } catch (const std::runtime_error& e) {
        throw cli::UsageError(flag_of(name) + ": " + e.what());
      }
    }
  if (cl.config.model.empty() && !cl.print_only) cl.config.model = shipped_model_path();
  return cl;
}

// Failures to inject, for the daemon's fault tests (engine/faults.h); never set in service.
std::shared_ptr<FaultPlan> injected_faults() {
  const char* spec = std::getenv("CAMDEPTH_INJECT_FAULTS");
  if (!spec || !*spec) return nullptr;
  std::fprintf(stderr, "camdepthd: CAMDEPTH_INJECT_FAULTS=%s: injecting device failures\n", spec);
  return FaultPlan::parse(spec);
}

std::unique_ptr<Engine> make_engine(const Config& c, const std::string& device,
                                    const std::shared_ptr<FaultPlan>& faults) {
  EngineOptions opt;
  opt.device = device;
  opt.cache_dir = c.cache_dir;
  opt.resolution.longest_side = c.longest_side;
  opt.limits = image_limits(c);
  opt.faults = faults;
  std::unique_ptr<Engine> engine = Engine::create(c.model, opt);
  const EngineInfo& info = engine->info();
  std::fprintf(stderr, "camdepthd: model %s (version %s) on %s, kernels %s in %.2f s\n",
               info.model_id.c_str(), info.model_version.c_str(), info.device_name.c_str(),
               info.kernels_from_cache ? "from the cache" : "built", info.kernel_build_seconds);
  return engine;
}

// Pings the systemd watchdog while the workers check in; a worker stuck longer than the
// watchdog interval stops the pings and systemd restarts the service.
void watchdog_loop(const std::atomic<bool>& stop, const std::atomic<Scheduler*>& scheduler) {
  const auto interval = systemd::watchdog_interval();
  if (!interval) return;
  while (!stop.load()) {
    const Scheduler* s = scheduler.load();
    if (!s || Clock::now() - s->heartbeat() < 2 * *interval) systemd::notify("WATCHDOG=1");
    std::this_thread::sleep_for(
        std::min<std::chrono::microseconds>(*interval, std::chrono::milliseconds(500)));
  }
}

// Each connection holds a descriptor: the soft limit (often 1024) is raised towards the hard
// one, and a warning says when max_connections cannot all be open.
void raise_descriptor_limit(int max_connections) {
  constexpr rlim_t kSpare = 64;  // model, cache, devices, listening socket, logs
  const rlim_t needed = static_cast<rlim_t>(max_connections) + kSpare;
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0 || limit.rlim_cur >= needed) return;
  limit.rlim_cur = std::min(needed, limit.rlim_max);
  setrlimit(RLIMIT_NOFILE, &limit);
  if (limit.rlim_cur < needed)
    std::fprintf(stderr,
                 "camdepthd: warning: %llu descriptors allowed (the hard limit), fewer than "
                 "max_connections %d needs; raise LimitNOFILE or lower max_connections\n",
                 static_cast<unsigned long long>(limit.rlim_cur), max_connections);
}

int serve(const Config& config) {
  raise_descriptor_limit(config.max_connections);
  // Signals go to one thread (sigwait below), not to whichever thread happens to run.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  Service service(config);
  HttpServer server(
      service.routes(), http_options(config),
      [&service](const std::string& e, int s, double t) { service.metrics().request(e, s, t); });
  service.set_connection_counts([&server] { return server.connections(); });
  const int port = server.bind(config.listen_host, config.listen_port);
  std::fprintf(stderr, "camdepthd: listening on %s://%s:%d\n",
               config.tls_certificate.empty() ? "http" : "https", config.listen_host.c_str(), port);
  std::thread http_thread([&server] { server.serve(); });

  std::atomic<Scheduler*> published{nullptr};
  std::atomic<bool> stop_watchdog{false};
  std::thread watchdog([&] { watchdog_loop(stop_watchdog, published); });
  std::unique_ptr<Scheduler> scheduler;
  int status = 0;
  try {
    const std::shared_ptr<FaultPlan> faults = injected_faults();
    std::vector<std::unique_ptr<Engine>> engines;
    for (const std::string& device : config.devices)
      engines.push_back(make_engine(config, device, faults));
    scheduler = std::make_unique<Scheduler>(
        std::move(engines), scheduler_options(config),
        [&service](int n, double s, const std::vector<double>& q) {
          service.metrics().batch(n, s, q);
        },
        [&config, faults](size_t worker) {
          return make_engine(config, config.devices[worker], faults);
        });
    const WorkingResolution r = scheduler->engine()->resolution();
    const int side = r.fixed_width > 0 ? r.fixed_width : r.longest_side;
    scheduler->warm_up(side, side * 3 / 4,
                       Intrinsics{side * 0.8, side * 0.8, side / 2.0, side * 3 / 8.0});
    published.store(scheduler.get());
    service.set_scheduler(scheduler.get());
    std::fprintf(stderr, "camdepthd: ready\n");
    systemd::notify("READY=1\nSTATUS=serving");
    int sig = 0;
    sigwait(&signals, &sig);
    std::fprintf(stderr, "camdepthd: %s, finishing the requests in flight\n",
                 sig == SIGTERM ? "SIGTERM" : "SIGINT");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "camdepthd: %s\n", e.what());
    status = 1;
  }
  systemd::notify("STOPPING=1");
  service.set_draining();
  server.stop();  // stops accepting; answers the requests already accepted
  http_thread.join();
  if (scheduler) scheduler->shutdown();
  stop_watchdog.store(true);
  watchdog.join();
  std::fprintf(stderr, "camdepthd: stopped\n");
  return status;
}

int run(const cli::Args& a) {
  CommandLine cl;
  try {
    cl = command_line(a);
    if (cl.print_only) {
      std::cout << config_file_text(cl.config);
      return 0;
    }
    check_config(cl.config);
    // The certificate and key are loaded here too, so that a bad pair is a configuration error.
    if (!cl.config.tls_certificate.empty())
      TlsContext(cl.config.tls_certificate, cl.config.tls_key);
  } catch (const cli::UsageError&) {
    throw;
  } catch (const std::exception& e) {
    std::cerr << "camdepthd: " << e.what() << "\n";
    return 2;
  }
  if (cl.check_only) {
    std::cout << "camdepthd: the configuration is valid\n";
    return 0;
  }
  // A backstop behind the declared-size check: OpenCV refuses to decode anything larger.
  setenv("OPENCV_IO_MAX_IMAGE_PIXELS", std::to_string(cl.config.max_pixels).c_str(), 1);
  try {
    return serve(cl.config);
  } catch (const std::exception& e) {
    std::cerr << "camdepthd: " << e.what() << "\n";
    return 1;
  }
}

// Every key of the config file is also a flag (queue_depth is --queue-depth); flags override
// the file.
cli::Program daemon_program() {
  std::vector<cli::Option> options = {
      {"config", "FILE", "the configuration file (deploy/camdepthd.conf shows every key)"},
      {"check-config", "", "validate the configuration (the file and the flags) and exit"},
      {"print-config", "",
       "print the configuration file that gives what the file and flags set, "
       "and exit"}};
  for (const ConfigKey& k : config_keys()) {
    options.push_back({flag_of(k.name).substr(2), k.values, config_flag_help(k)});
    if (k.former_name.empty()) continue;
    options.push_back(
        {flag_of(k.former_name).substr(2), k.values, "the former name of " + flag_of(k.name)});
    options.back().hidden = true;
  }
  return {cli::Command{"camdepthd",
                       "the camdepth depth service: POST /v1/predict over HTTP",
                       "camdepthd loads the model on each configured OpenCL device, serves "
                       "proto/openapi.yaml, and runs as a systemd notify service (READY after "
                       "warm-up, the watchdog, STOPPING on SIGTERM). Every key of the "
                       "configuration file is also a flag: --queue-depth 32 sets queue_depth, "
                       "and flags override the file.",
                       {},
                       options,
                       run},
          "0  clean shutdown, or a valid configuration\n1  runtime failure (device, model, "
          "socket)\n2  bad command line or configuration",
          8};
}

}  // namespace
}  // namespace camdepth::server

int main(int argc, char** argv) {
  camdepth::server::keep_freed_blocks_in_heap();
  // OpenCV decodes EXR only when asked to, before its first image call.
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  return camdepth::cli::run_program(camdepth::server::daemon_program(), argc, argv);
}
