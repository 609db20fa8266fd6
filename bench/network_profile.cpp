#include "bench/network_profile.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <random>
#include <sstream>

#include "engine/executor.h"

namespace camdepth::bench {

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

template <class Run>
double median_seconds(int repeats, Run&& run) {
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    run();
    times.push_back(seconds_since(t0));
  }
  return median(times);
}

struct EngineSetup {
  PackedWeights weights;
  std::unique_ptr<Executor> executor;
  cl::Buffer rgb;
};

std::unique_ptr<EngineSetup> prepare(Device& d, const NetworkRun& r) {
  auto s = std::make_unique<EngineSetup>();
  s->weights = pack_weights(d, r.graph, r.model->folded());
  s->executor = std::make_unique<Executor>(d, r.graph, s->weights);
  s->rgb = cl::Buffer(d.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, r.rgb.size(),
                      const_cast<uint8_t*>(r.rgb.data()));
  return s;
}

double max_difference(const std::vector<float>& got, const std::vector<float>& want) {
  if (got.size() != want.size()) return INFINITY;
  double diff = 0, scale = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    diff = std::max(diff, double(std::abs(got[i] - want[i])));
    scale = std::max(scale, double(std::abs(want[i])));
  }
  return diff / std::max(scale, 1e-12);
}

bool is_model_file(const std::string& net) {
  return std::filesystem::path(net).extension() == ".safetensors";
}

// A model file's rows go by its file name: fine-tunes of one architecture share its name.
std::string name_of(const NetworkRun& r) {
  if (!is_model_file(r.config.arch)) return r.model->arch.name;
  return std::filesystem::path(r.config.arch).stem().string();
}

}  // namespace

std::shared_ptr<const Model> model_for(const std::string& arch) {
  static std::map<std::string, std::shared_ptr<const Model>> cache;
  auto& m = cache[arch];
  if (m) return m;
  if (arch == "shipped") {
    m = std::make_shared<Model>(Model::load(shipped_model_path()));
  } else if (is_model_file(arch)) {
    m = std::make_shared<Model>(Model::load(arch));
  } else {
    std::ifstream in(std::string(CAMDEPTH_SOURCE_DIR) + "/models/arch/" + arch + ".json");
    if (!in) throw std::runtime_error("no architecture models/arch/" + arch + ".json");
    m = std::make_shared<Model>(
        Model::random(Architecture::from_json(nlohmann::json::parse(in)), 1));
  }
  return m;
}

NetworkRun describe(const Config& c) {
  NetworkRun r;
  r.config = c;
  r.model = model_for(c.arch);
  r.graph = build_graph(r.model->arch, c.n, c.h, c.w);
  r.k.assign(c.n, Intrinsics{c.w * 0.8, c.w * 0.8, c.w / 2.0, c.h / 2.0});
  r.rgb.resize(size_t(c.n) * c.w * c.h * 3);
  std::mt19937 rng(1);
  for (auto& b : r.rgb) b = uint8_t(rng());
  return r;
}

NetworkRun time_engine(Device& d, const Config& c, int repeats) {
  NetworkRun r = describe(c);
  auto s = prepare(d, r);
  auto run = [&] {
    s->executor->enqueue(s->rgb, c.w, c.h, r.k);
    d.queue().finish();
  };
  run();  // warm-up: compiles per-shape variants
  r.engine_output = download(d, s->executor->tensor(r.graph.depth_output), 2);
  r.engine_seconds = median_seconds(repeats, run);
  r.device_mib = s->executor->device_bytes() / 1048576.0;
  std::cerr << name_of(r) << " n=" << c.n << " " << c.w << "x" << c.h << ": engine "
            << r.engine_seconds * 1e3 << " ms\n";
  return r;
}

TorchTiming time_runner(TorchRunner& runner, const NetworkRun& r, int repeats) {
  const torch::Tensor rgb = torch::from_blob(
      const_cast<uint8_t*>(r.rgb.data()), {r.config.n, r.config.h, r.config.w, 3}, torch::kUInt8);
  torch::Tensor out = runner.run(rgb);  // warm-up: oneDNN builds its primitives
  TorchTiming t;
  t.seconds = median_seconds(repeats, [&] { out = runner.run(rgb); });
  out = out.contiguous();
  t.max_difference =
      max_difference(std::vector<float>(out.data_ptr<float>(), out.data_ptr<float>() + out.numel()),
                     r.engine_output);
  std::cerr << name_of(r) << " n=" << r.config.n << " " << r.config.w << "x" << r.config.h
            << ": libtorch " << t.seconds * 1e3 << " ms\n";
  return t;
}

std::string whole_network_table(const std::vector<NetworkRun>& runs, const Peak& peak,
                                bool with_torch) {
  std::ostringstream o;
  o << "| network | batch | input | GFLOP | engine (ms) | GFLOP/s | % of peak | device buffers "
       "(MiB) |";
  if (with_torch)
    o << " libtorch eager (ms) | libtorch tuned (ms) | tuned layout | engine / best libtorch | max "
         "rel. difference |";
  o << "\n| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: |";
  if (with_torch) o << " ---: | ---: | --- | ---: | ---: |";
  o << "\n";
  for (const NetworkRun& r : runs) {
    const double gf = r.graph.flops() / 1e9, t = r.engine_seconds;
    o << "| " << name_of(r) << " | " << r.config.n << " | " << r.config.w << "x" << r.config.h
      << " | " << std::fixed << std::setprecision(2) << gf << " | " << std::setprecision(1)
      << t * 1e3 << " | " << std::setprecision(0) << gf / t << " | " << 100 * gf / t / peak.all
      << " | " << std::setprecision(1) << r.device_mib << " |";
    if (with_torch) {
      const double best = std::min(r.torch_eager.seconds, r.torch_tuned.seconds);
      o << " " << r.torch_eager.seconds * 1e3 << " | " << r.torch_tuned.seconds * 1e3 << " | "
        << r.tuned_layout << " | " << std::setprecision(2) << t / best << " | " << std::scientific
        << std::setprecision(1)
        << std::max(r.torch_eager.max_difference, r.torch_tuned.max_difference) << std::fixed
        << " |";
    }
    o << "\n";
  }
  return o.str();
}

void check_agreement(const std::vector<NetworkRun>& runs) {
  for (const NetworkRun& r : runs)
    for (const TorchTiming* t : {&r.torch_eager, &r.torch_tuned})
      if (!(t->max_difference < 1e-3))
        throw std::runtime_error("libtorch and the engine disagree on " + name_of(r) + " " +
                                 std::to_string(r.config.w) + "x" + std::to_string(r.config.h) +
                                 ": max relative difference " + std::to_string(t->max_difference));
}

void replace_section(const std::string& file, const std::string& text) {
  std::ifstream in(file);
  std::string all((std::istreambuf_iterator<char>(in)), {});
  const std::string begin = "<!-- profile:begin -->", end = "<!-- profile:end -->";
  const size_t b = all.find(begin), e = all.find(end);
  if (b == std::string::npos || e == std::string::npos || e < b)
    throw std::runtime_error(file + " has no " + begin + " ... " + end + " section");
  std::ofstream(file) << all.substr(0, b + begin.size()) + "\n" + text + all.substr(e);
}

}  // namespace camdepth::bench
