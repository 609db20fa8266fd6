// camdepth_profile: the engine's whole-network and per-layer timings on one device, and with
// --compare the same networks through libtorch side by side, in one process, as Markdown.
//
//   camdepth_profile [--device D] [--repeats N] [--compare] [--quick] [--nets A,B]
//                    [--sizes WxH,...] [--no-layers] [--layers-at NxWxH] [--write FILE]
//
// Whole networks: the shipped model ("shipped", its trained weights), the previous camdepth-small
// and a ResNet-50 encoder (models/arch/*.json; --nets picks some, "shipped", an architecture's
// file name, random weights: speed does not depend on them, or a model file's path), batch 1
// and 4, at 256x192, 320x320 and 640x480 or --sizes (--quick: the shipped model at 256x192 only),
// median of N runs after a warm-up run. The engine enqueues each run whole on one in-order queue
// and waits once. --compare runs the same graph and weights through libtorch (see torch_runner.h),
// eager and tuned, and fails if its output differs from the engine's. Per layer: every node of the
// shipped model at 640x480, batch 1 (--layers-at picks another batch and size), enqueued and
// waited for on its own, against the measured FMA peak of the host.
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <thread>

#include "bench/fma_peak.h"
#include "bench/network_profile.h"
#include "bench/process_memory.h"
#include "bench/torch_runner.h"
#include "data/synth.h"
#include "engine/device.h"
#include "engine/model.h"

namespace camdepth::bench {
namespace {

struct Options {
  std::string device, write;
  std::vector<std::string> nets{"shipped", "small", "resnet50"};
  std::vector<cv::Size> sizes{{256, 192}, {320, 320}, {640, 480}};
  Config layers_at{"shipped", 1, 640, 480};
  int repeats = 5;
  bool compare = false, quick = false, layers = true;
};

std::vector<Config> configs(const Options& o) {
  if (o.quick) return {{"shipped", 1, 256, 192}, {"shipped", 2, 256, 192}};
  std::vector<Config> out;
  for (const std::string& arch : o.nets)
    for (const cv::Size& s : o.sizes)
      for (int n : {1, 4}) out.push_back({arch, n, s.width, s.height});
  return out;
}

// Times every configuration through libtorch: eager with the default allocator first, then,
// after raising the malloc thresholds (so fresh output buffers reuse heap pages instead of
// faulting in new ones), the tuned runner in each layout. The allocator change cannot be
// undone, which is why all eager runs come first.
void time_torch(std::vector<NetworkRun>& runs, int repeats) {
  at::set_num_threads(int(std::max(1u, std::thread::hardware_concurrency())));
  torch::NoGradGuard no_grad;
  for (NetworkRun& r : runs) {
    auto eager = make_eager_runner(r.graph, *r.model, r.k);
    r.torch_eager = time_runner(*eager, r, repeats);
  }
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 64 << 20);
  for (NetworkRun& r : runs)
    for (TorchLayout layout :
         {TorchLayout::kNchw, TorchLayout::kChannelsLast, TorchLayout::kBlocked}) {
      auto tuned = make_tuned_runner(r.graph, *r.model, r.k, layout);
      const TorchTiming t = time_runner(*tuned, r, repeats);
      if (r.torch_tuned.seconds == 0 || t.seconds < r.torch_tuned.seconds) {
        r.torch_tuned = t;
        r.tuned_layout = layout_name(layout);
      }
    }
}

std::string machine_section(const Device& d, double open_s, const Peak& peak) {
  std::ostringstream o;
  o << "Device: " << d.info().name << " (" << d.info().platform << ", driver "
    << d.info().driver_version << ", " << d.info().compute_units << " compute units, tunables row `"
    << d.params().row << "`). Kernels "
    << (d.built_from_cache() ? "loaded from the cache" : "built") << " in " << std::fixed
    << std::setprecision(2) << d.build_seconds() << " s (device open " << open_s << " s).\n\n"
    << "FP32 FMA peak of the host, measured (" << fma_peak_isa() << "): " << std::setprecision(0)
    << peak.all << " GFLOP/s on " << peak.threads << " threads, " << peak.one
    << " GFLOP/s on one.\n";
  return o.str();
}

int run(const Options& opt) {
  const auto start = Clock::now();
  auto d = Device::open(opt.device, "");
  const double open_s = seconds_since(start);
  Peak peak;
  peak.threads = int(std::max(1u, std::thread::hardware_concurrency()));
  peak.all = measure_fma_peak(peak.threads);
  peak.one = measure_fma_peak(1);
  std::cerr << "FMA peak: " << peak.all << " GFLOP/s (" << peak.threads << " threads)\n";

  std::vector<NetworkRun> runs;
  for (const Config& c : configs(opt)) runs.push_back(time_engine(*d, c, opt.repeats));
  // High-water marks of the process: the engine's runs, then libtorch's on top.
  const double engine_rss = peak_resident_mib();
  reset_peak_resident();
  if (opt.compare) time_torch(runs, opt.repeats);
  const double torch_rss = peak_resident_mib();
  // Once more at the end: a busy moment of a shared host must not lower the yardstick.
  peak.all = std::max(peak.all, measure_fma_peak(peak.threads));
  peak.one = std::max(peak.one, measure_fma_peak(1));

  std::ostringstream md;
  md << machine_section(*d, open_s, peak) << "\n### Whole network (median of " << opt.repeats
     << " runs)\n\n"
     << whole_network_table(runs, peak, opt.compare) << "\nPeak RSS of the process: " << std::fixed
     << std::setprecision(0) << engine_rss << " MiB over the engine's runs";
  if (opt.compare) md << ", " << torch_rss << " MiB over libtorch's (after them)";
  md << ".\n";
  if (!opt.quick && opt.layers)
    md << "\n### Per layer: " << model_for("shipped")->arch.name << ", batch " << opt.layers_at.n
       << ", " << opt.layers_at.w << "x" << opt.layers_at.h << "\n\n"
       << per_layer_table(*d, opt.repeats, opt.layers_at, peak);
  std::cout << md.str();
  if (!opt.write.empty()) replace_section(opt.write, md.str());
  if (opt.compare) check_agreement(runs);
  return 0;
}

// "NxWxH", e.g. 4x256x192: batch N of W x H images.
Config parse_layer_config(const std::string& text) {
  const size_t x = text.find('x');
  if (x == std::string::npos) throw std::runtime_error("--layers-at needs NxWxH, got " + text);
  const int n = std::stoi(text.substr(0, x));
  const std::vector<cv::Size> size = data::parse_sizes(text.substr(x + 1));
  if (n < 1 || size.size() != 1) throw std::runtime_error("--layers-at needs NxWxH, got " + text);
  return {"shipped", n, size[0].width, size[0].height};
}

constexpr const char* kUsage =
    "usage: camdepth_profile [--device D] [--repeats N] [--compare] [--quick] [--nets A,B]\n"
    "                        [--sizes WxH,...] [--no-layers] [--layers-at NxWxH] [--write FILE]\n"
    "Times whole networks (the shipped model, small, resnet50 or --nets; batch 1 and 4 at\n"
    "256x192, 320x320, 640x480 or --sizes) and the shipped model's layers (--layers-at, "
    "1x640x480)\n"
    "on the engine, with --compare beside libtorch; Markdown on stdout, or into FILE's section.\n";

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      std::exit(0);
    }
    if (a == "--compare") {
      o.compare = true;
      continue;
    }
    if (a == "--quick") {
      o.quick = true;
      continue;
    }
    if (a == "--no-layers") {
      o.layers = false;
      continue;
    }
    if (i + 1 >= argc) throw std::runtime_error("missing value for " + a);
    if (a == "--device")
      o.device = argv[++i];
    else if (a == "--repeats")
      o.repeats = std::max(1, std::stoi(argv[++i]));
    else if (a == "--write")
      o.write = argv[++i];
    else if (a == "--nets") {
      o.nets.clear();
      std::stringstream list(argv[++i]);
      for (std::string net; std::getline(list, net, ',');) o.nets.push_back(net);
    } else if (a == "--sizes") {
      o.sizes = data::parse_sizes(argv[++i]);
    } else if (a == "--layers-at") {
      o.layers_at = parse_layer_config(argv[++i]);
    } else
      throw std::runtime_error("unknown option " + a);
  }
  return o;
}

}  // namespace
}  // namespace camdepth::bench

int main(int argc, char** argv) {
  try {
    return camdepth::bench::run(camdepth::bench::parse(argc, argv));
  } catch (const std::exception& e) {
    std::cerr << "camdepth_profile: " << e.what() << " (--help for the usage)\n";
    return 1;
  }
}
