// camdepth_profile: whole-network and per-layer timings on one device, as Markdown.
//
//   camdepth_profile [--device D] [--repeats N] [--write docs/PERFORMANCE.md]
//
// Whole network: small and ResNet-50 architectures with random weights, batch 1 and 4, at
// 256x192 and 640x480; median of N runs after a warm-up run, each run enqueued whole and
// waited for once. Per layer: every node of the small network at 640x480, batch 1, enqueued
// and waited for on its own (so per-layer times include one launch + wait each).
#include <algorithm>
#include <chrono>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <random>
#include <sstream>

#include "engine/device.h"
#include "engine/error.h"
#include "engine/executor.h"
#include "engine/model.h"

namespace camdepth {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

Architecture load_arch(const std::string& name) {
  std::ifstream in(std::string(CAMDEPTH_SOURCE_DIR) + "/models/arch/" + name + ".json");
  return Architecture::from_json(nlohmann::json::parse(in));
}

struct Setup {
  Graph graph;
  PackedWeights weights;
  std::unique_ptr<Executor> executor;
  cl::Buffer rgb;
  std::vector<Intrinsics> k;
};

std::unique_ptr<Setup> prepare(Device& d, const Architecture& arch, int n, int w, int h) {
  auto s = std::make_unique<Setup>();
  s->graph = build_graph(arch, n, h, w);
  s->weights = pack_weights(d, s->graph, Model::random(arch, 1).folded());
  s->executor = std::make_unique<Executor>(d, s->graph, s->weights);
  std::vector<uint8_t> rgb(size_t(n) * w * h * 3);
  std::mt19937 rng(1);
  for (auto& b : rgb) b = uint8_t(rng());
  s->rgb = cl::Buffer(d.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, rgb.size(), rgb.data());
  s->k.assign(n, Intrinsics{w * 0.8, w * 0.8, w / 2.0, h / 2.0});
  return s;
}

std::string whole_network_table(Device& d, int repeats) {
  std::ostringstream o;
  o << "| network | batch | input | GFLOP | time (ms) | ms / image | GFLOP/s | device buffers "
       "(MiB) |\n"
    << "| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: |\n";
  for (const std::string name : {"small", "resnet50"}) {
    const Architecture arch = load_arch(name);
    for (auto [w, h] : {std::pair{256, 192}, {640, 480}})
      for (int n : {1, 4}) {
        auto s = prepare(d, arch, n, w, h);
        s->executor->enqueue(s->rgb, w, h, s->k);  // warm-up: compiles per-shape variants
        d.queue().finish();
        std::vector<double> times;
        for (int r = 0; r < repeats; ++r) {
          const auto t0 = Clock::now();
          s->executor->enqueue(s->rgb, w, h, s->k);
          d.queue().finish();
          times.push_back(seconds_since(t0));
        }
        const double t = median(times), gf = s->graph.flops() / 1e9;
        o << "| " << arch.name << " | " << n << " | " << w << "x" << h << " | " << std::fixed
          << std::setprecision(2) << gf << " | " << std::setprecision(1) << t * 1e3 << " | "
          << t * 1e3 / n << " | " << std::setprecision(0) << gf / t << " | " << std::setprecision(1)
          << s->executor->device_bytes() / 1048576.0 << " |\n";
        std::cerr << arch.name << " n=" << n << " " << w << "x" << h << ": " << t * 1e3 << " ms\n";
      }
  }
  return o.str();
}

std::string op_name(OpKind k) {
  switch (k) {
    case OpKind::kInputConvert:
      return "input";
    case OpKind::kConv:
      return "conv";
    case OpKind::kDeconv:
      return "upconv";
    case OpKind::kMaxPool:
      return "maxpool";
    case OpKind::kResize:
      return "resize";
    case OpKind::kCamMaps:
      return "camconv maps";
    case OpKind::kHeads:
      return "heads";
  }
  return "?";
}

std::string per_layer_table(Device& d, int repeats, const std::string& arch_name, int w, int h) {
  const Architecture arch = load_arch(arch_name);
  auto s = prepare(d, arch, 1, w, h);
  Executor& ex = *s->executor;
  ex.set_inputs(s->rgb, w, h, s->k);
  std::ostringstream o;
  o << "| # | layer | op | shape out | kernel | GFLOP | time (ms) | GFLOP/s |\n"
    << "| ---: | --- | --- | --- | --- | ---: | ---: | ---: |\n";
  double total = 0, conv3 = 0, conv3_flops = 0, other = 0;
  for (size_t i = 0; i < s->graph.nodes.size(); ++i) {
    const Node& nd = s->graph.nodes[i];
    ex.enqueue_node(i);  // warm-up
    d.queue().finish();
    std::vector<double> times;
    for (int r = 0; r < std::max(3, repeats); ++r) {
      const auto t0 = Clock::now();
      ex.enqueue_node(i);
      d.queue().finish();
      times.push_back(seconds_since(t0));
    }
    const double t = median(times);
    const TensorDef& out = s->graph.tensors[nd.output.tensor];
    const TensorDef& in = s->graph.tensors[std::max(0, nd.input.tensor)];
    double flops = 0;
    if (nd.kind == OpKind::kConv)
      flops = 2.0 * out.h * out.w * nd.cout * nd.cin * nd.kernel * nd.kernel;
    if (nd.kind == OpKind::kDeconv) flops = 2.0 * in.h * in.w * nd.cout * nd.cin * 16;
    total += t;
    if (nd.kind == OpKind::kConv && nd.kernel == 3 && nd.stride == 1) {
      conv3 += t;
      conv3_flops += flops;
    } else if (nd.kind != OpKind::kConv) {
      other += t;
    }
    std::ostringstream shape, kernel;
    shape << out.segments[std::max(0, nd.output.segment)].channels << "x" << out.h << "x" << out.w;
    if (nd.kind == OpKind::kConv || nd.kind == OpKind::kDeconv)
      kernel << nd.cin << "->" << nd.cout << " " << nd.kernel << "x" << nd.kernel << "/"
             << nd.stride;
    o << "| " << i << " | " << (nd.name.empty() ? out.name : nd.name) << " | " << op_name(nd.kind)
      << " | " << shape.str() << " | " << kernel.str() << " | " << std::fixed
      << std::setprecision(3) << flops / 1e9 << " | " << std::setprecision(2) << t * 1e3 << " | "
      << std::setprecision(0) << (flops > 0 ? flops / t / 1e9 : 0) << " |\n";
  }
  o << "\nSum of layers: " << std::fixed << std::setprecision(1) << total * 1e3
    << " ms. Stride-1 3x3 convolutions: " << conv3 * 1e3 << " ms at " << std::setprecision(0)
    << conv3_flops / conv3 / 1e9
    << " GFLOP/s. Ops other than convolutions: " << std::setprecision(1) << other * 1e3 << " ms ("
    << std::setprecision(0) << 100 * other / total << "%).\n";
  return o.str();
}

int run(int argc, char** argv) {
  std::string device, write;
  int repeats = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) throw std::runtime_error("missing value for " + a);
    if (a == "--device")
      device = argv[++i];
    else if (a == "--repeats")
      repeats = std::max(1, std::stoi(argv[++i]));
    else if (a == "--write")
      write = argv[++i];
    else
      throw std::runtime_error("unknown option " + a);
  }
  const auto start = Clock::now();
  auto d = Device::open(device, "");
  const double open_s = seconds_since(start);
  std::ostringstream md;
  md << "Device: " << d->info().name << " (" << d->info().platform << ", driver "
     << d->info().driver_version << ", " << d->info().compute_units
     << " compute units, tunables row `" << d->params().row << "`). Kernels "
     << (d->built_from_cache() ? "loaded from the cache" : "built") << " in " << std::fixed
     << std::setprecision(2) << d->build_seconds() << " s (device open " << open_s
     << " s).\n\n### Whole network (median of " << repeats << " runs)\n\n"
     << whole_network_table(*d, repeats) << "\n### Per layer: camdepth-small, batch 1, 640x480\n\n"
     << per_layer_table(*d, repeats, "small", 640, 480);
  std::cout << md.str();
  if (!write.empty()) {
    // Replace the generated section of the file, keep the rest.
    std::ifstream in(write);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const std::string begin = "<!-- profile:begin -->", end = "<!-- profile:end -->";
    const size_t b = text.find(begin), e = text.find(end);
    if (b == std::string::npos || e == std::string::npos || e < b)
      throw std::runtime_error(write + " has no " + begin + " ... " + end + " section");
    text = text.substr(0, b + begin.size()) + "\n" + md.str() + text.substr(e);
    std::ofstream(write) << text;
  }
  return 0;
}

}  // namespace
}  // namespace camdepth

int main(int argc, char** argv) {
  try {
    return camdepth::run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "camdepth_profile: " << e.what() << "\n";
    return 1;
  }
}
