// The renderer as a training data source: images per second at 256x192 (one ray per pixel,
// as camdepth-train renders), procedural against furnished rooms, and the cost of reading a
// furniture model and building its hierarchy.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>

#include "data/render/catalog.h"
#include "data/synth.h"

namespace camdepth::bench {
namespace {

constexpr int kScenes = 24;

// The installed catalogue, or null after marking the benchmark skipped.
std::shared_ptr<const render::FurnitureCatalog> catalogue_or_skip(benchmark::State& state) {
  auto catalog = render::FurnitureCatalog::installed();
  if (!catalog) state.SkipWithError("sweethome3d-furniture is not installed");
  return catalog;
}

data::SynthOptions options(double furnished) {
  data::SynthOptions o;
  o.render.samples_per_axis = 1;
  o.render.threads = 2;
  o.furnished = furnished;
  return o;
}

// Scene generation included: training draws a new scene for every sample.
void BM_RenderSample(benchmark::State& state) {
  const bool furnished = state.range(0) != 0;
  if (furnished && !catalogue_or_skip(state)) return;
  const data::SynthOptions o = options(furnished ? 1 : 0);
  const data::Camera camera{{256, 192}, {221.7, 221.7, 128, 96}};  // 60 degrees across
  // Reading the models is a one-off per piece; measure the steady state.
  for (int s = 0; s < kScenes && furnished; ++s) data::synth_scene(uint64_t(s), o);
  int64_t scene = 0;
  for (auto _ : state) {
    const data::SynthView v =
        data::render_sample(uint64_t(scene % kScenes), int(scene / kScenes), camera, o);
    benchmark::DoNotOptimize(v.sample.depth.data);
    ++scene;
  }
  state.counters["images/s"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderSample)
    ->ArgName("furnished")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_FurnishRoom(benchmark::State& state) {
  if (!catalogue_or_skip(state)) return;
  const data::SynthOptions o = options(1);
  for (int s = 0; s < kScenes; ++s) data::synth_scene(uint64_t(s), o);
  int64_t scene = 0;
  for (auto _ : state) {
    const render::Scene s = data::synth_scene(uint64_t(scene++ % kScenes), o);
    benchmark::DoNotOptimize(s.meshes.data());
  }
}
BENCHMARK(BM_FurnishRoom)->Unit(benchmark::kMillisecond);

// The largest of the first pieces of the catalogue: reading it from its library (unzip, OBJ,
// MTL, textures) and building its hierarchy, then the build alone.
size_t largest_piece(const render::FurnitureCatalog& catalog) {
  size_t best = 0, triangles = 0;
  for (size_t i = 0; i < std::min<size_t>(60, catalog.pieces().size()); ++i) {
    try {
      const size_t n = catalog.mesh(i)->triangles.size();
      if (n > triangles) best = i, triangles = n;
    } catch (const std::exception&) {
    }
  }
  return best;
}

std::string furniture_folder() {
  const char* env = std::getenv("CAMDEPTH_FURNITURE_DIR");
  return env && *env ? env : "/usr/share/sweethome3d/furniture";
}

void BM_ReadPiece(benchmark::State& state) {
  const auto installed = catalogue_or_skip(state);
  if (!installed) return;
  const size_t piece = largest_piece(*installed);
  size_t triangles = 0;
  for (auto _ : state) {
    const auto fresh = render::FurnitureCatalog::load(furniture_folder());  // nothing cached
    triangles = fresh->mesh(piece)->triangles.size();
  }
  state.SetLabel(installed->pieces()[piece].name + ", " + std::to_string(triangles) + " triangles");
}
BENCHMARK(BM_ReadPiece)->Unit(benchmark::kMillisecond)->Iterations(5);

std::string resident_memory() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmRSS:", 0) == 0) return "resident " + line.substr(6);
  return "resident ?";
}

// Every model of the catalogue, as a long training run ends up holding them.
void BM_ReadAllPieces(benchmark::State& state) {
  if (!catalogue_or_skip(state)) return;
  size_t triangles = 0, refused = 0, pieces = 0;
  for (auto _ : state) {
    const auto fresh = render::FurnitureCatalog::load(furniture_folder());
    pieces = fresh->pieces().size();
    for (size_t i = 0; i < pieces; ++i) {
      try {
        triangles += fresh->mesh(i)->triangles.size();
      } catch (const std::exception&) {
        ++refused;
      }
    }
  }
  state.SetLabel(std::to_string(pieces) + " pieces, " + std::to_string(triangles) + " triangles, " +
                 std::to_string(refused) + " refused, " + resident_memory());
}
BENCHMARK(BM_ReadAllPieces)->Unit(benchmark::kSecond)->Iterations(1);

void BM_BuildHierarchy(benchmark::State& state) {
  const auto installed = catalogue_or_skip(state);
  if (!installed) return;
  const size_t piece = largest_piece(*installed);
  render::Mesh copy = *installed->mesh(piece);
  for (auto _ : state) {
    copy.build();
    benchmark::DoNotOptimize(copy.node_count());
  }
  state.counters["Mtriangles/s"] =
      benchmark::Counter(double(state.iterations()) * double(copy.triangles.size()) / 1e6,
                         benchmark::Counter::kIsRate);
  state.SetLabel(installed->pieces()[piece].name + ", " + std::to_string(copy.triangles.size()) +
                 " triangles");
}
BENCHMARK(BM_BuildHierarchy)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace camdepth::bench

BENCHMARK_MAIN();
