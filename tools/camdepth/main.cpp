// camdepth: the offline command. Lists devices, runs a model on an image, makes and
// inspects model files. Exit codes: 0 ok, 1 runtime failure (device, I/O), 2 usage or
// invalid input, 3 invalid model file.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "engine/device.h"
#include "engine/engine.h"
#include "engine/error.h"
#include "engine/graph.h"
#include "engine/model.h"
#include "io/images.h"
#include "io/maps.h"
#include "tools/camdepth/commands.h"

namespace camdepth::cli {
namespace {

std::pair<int, int> parse_size(const std::string& s) {
  int w = 0, h = 0;
  char x = 0;
  if (std::sscanf(s.c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w <= 0 || h <= 0)
    throw UsageError("size must be WxH, got " + s);
  return {w, h};
}

const char* kDefaultOutputs = "inverse_depth,confidence,normals,preview";

std::vector<io::Output> parse_outputs(const std::string& list) {
  std::vector<io::Output> outputs;
  std::stringstream s(list);
  for (std::string name; std::getline(s, name, ',');) {
    const auto o = io::parse_output(name);
    if (!o) throw UsageError("unknown output '" + name + "'");
    if (std::find(outputs.begin(), outputs.end(), *o) == outputs.end()) outputs.push_back(*o);
  }
  if (outputs.empty()) throw UsageError("--outputs is empty");
  return outputs;
}

int devices() {
  const auto list = list_devices();
  for (const DeviceInfo& d : list)
    std::cout << d.index << ": " << d.name << " [" << d.type_name << "] " << d.platform
              << ", driver " << d.driver_version << ", " << d.compute_units << " compute units, "
              << d.global_memory / (1 << 20) << " MiB\n";
  return 0;
}

int predict(const Args& a) {
  const auto [fx, fy, cx, cy] = a.intrinsics();
  const Intrinsics k{fx, fy, cx, cy};
  const std::string out = a.need("out");
  const std::string format = a.get("format", "exr");
  const auto map_format = io::parse_format(format);
  if (!map_format) throw UsageError("--format is exr or png");
  const std::vector<io::Output> outputs = parse_outputs(a.get("outputs", kDefaultOutputs));

  EngineOptions opt;
  opt.device = a.get("device");
  opt.cache_dir = a.get("cache-dir");
  if (a.has("longest-side"))
    opt.resolution.longest_side = static_cast<int>(a.number("longest-side"));
  if (a.has("size"))
    std::tie(opt.resolution.fixed_width, opt.resolution.fixed_height) = parse_size(a.get("size"));
  const cv::Mat image = io::read_rgb(a.positional[0]);
  const auto engine = Engine::create(a.get("model", shipped_model_path()), opt);
  const Prediction p = engine->predict(image, k);
  io::write_outputs(p, image, outputs, *map_format, out);
  const Geometry& g = p.geometry;
  std::cout << "model " << engine->info().model_id << " (version " << engine->info().model_version
            << ") on " << engine->info().device_name << "\nimage " << g.image_width << "x"
            << g.image_height << " -> network " << g.valid_width << "x" << g.valid_height
            << " (padded " << g.padded_width << "x" << g.padded_height
            << "), fx=" << g.network_intrinsics.fx << " fy=" << g.network_intrinsics.fy
            << " cx=" << g.network_intrinsics.cx << " cy=" << g.network_intrinsics.cy << "\nwrote "
            << a.get("outputs", kDefaultOutputs) << " (" << format << ") to " << out << "\n";
  return 0;
}

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(ErrorKind::kIo, path + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    fail(ErrorKind::kInvalidModel, path + ": not valid JSON: " + e.what());
  }
}

int model_init(const Args& a) {
  const Architecture arch = Architecture::from_json(read_json_file(a.need("arch")));
  const double seed = a.number("seed");
  if (seed < 0) throw UsageError("--seed must be >= 0");
  Model m = Model::random(arch, static_cast<uint64_t>(seed));
  m.save(a.need("out"), a.flag("f16"));
  std::cout << "wrote " << a.need("out") << ": " << arch.name << ", " << m.parameter_count()
            << " parameters\n";
  return 0;
}

// Weights from elsewhere (FastDepth, with the names models/arch/fastdepth.json gives its
// layers) wrapped with an architecture into a camdepth model file. Without --arch the file
// must be a camdepth model (a training run's, say) and keeps its own architecture, which is
// how a run's float32 model becomes a shipped F16 file with its version.
int model_import(const Args& a) {
  const std::string in = a.positional[0];
  SafetensorsFile file = read_safetensors(in);
  if (!a.has("arch") && !file.metadata.count("architecture"))
    throw UsageError(in +
                     " has no architecture of its own (not a camdepth model file): give --arch");
  Model m = a.has("arch")
                ? Model::with_weights(Architecture::from_json(read_json_file(a.get("arch"))),
                                      std::move(file.tensors), in)
                : Model::from_file(std::move(file), in);
  m.id = a.get("id", m.arch.name);
  m.version = a.get("version", "imported");
  m.save(a.need("out"), a.flag("f16"));
  std::cout << "wrote " << a.need("out") << ": " << m.id << " (" << m.arch.name << "), "
            << m.parameter_count() << " parameters from " << in << "\n";
  return 0;
}

int model_info(const Args& a) {
  const Model m = Model::load(a.positional[0]);
  int w = 256, h = 192;
  if (a.has("size")) std::tie(w, h) = parse_size(a.get("size"));
  const int mult = m.arch.size_multiple;
  const int pw = (w + mult - 1) / mult * mult, ph = (h + mult - 1) / mult * mult;
  const Graph g = build_graph(m.arch, 1, ph, pw);
  std::cout << "model:        " << m.id << " (version " << m.version << ")\n"
            << "parameters:   " << m.parameter_count() << "\n"
            << "FLOPs:        " << g.flops() / 1e9 << " G at " << pw << "x" << ph << "\n"
            << "architecture: " << m.arch.to_json().dump(2) << "\n";
  return 0;
}

Command predict_command() {
  std::vector<Option> options = intrinsics_options();
  const std::vector<Option> rest = {
      {"out", "DIR", "where the maps go: DIR/<output>.<exr|png>", true},
      {"model", "M.safetensors", "the model file ($CAMDEPTH_MODEL, else the shipped model)"},
      device_option(),
      {"format", "FORMAT", "the maps' format (exr)", false, false, {"exr", "png"}},
      longest_side_option(),
      {"size", "WxH", "the network's input size, fixed"},
      cache_dir_option(),
      {"outputs", "NAME,...",
       "what to write: inverse_depth, depth, confidence, normals, preview, points "
       "(inverse_depth,confidence,normals,preview)"}};
  options.insert(options.end(), rest.begin(), rest.end());
  return {"predict", "inverse depth, confidence and normals of one image",
          "",        {{"IMAGE", "the image (PNG, JPEG, ...)"}},
          options,   predict};
}

Command model_command() {
  Command init{"init",
               "a model with random weights",
               "",
               {},
               {{"arch", "ARCH.json", "the architecture", true},
                {"seed", "N", "the seed of the weights, >= 0", true},
                {"out", "M.safetensors", "the model file to write", true},
                {"f16", "", "store the weights as float16"}},
               model_init};
  Command import{"import",
                 "a model file from pretrained weights (FastDepth) and an architecture",
                 "The weights' names are those the architecture gives its layers; a weight that "
                 "is missing or of the wrong shape is named in the error (exit code 3).",
                 {{"WEIGHTS.safetensors", "the weights"}},
                 {{"arch", "ARCH.json",
                   "the architecture (the file's own, where it is a camdepth model file)"},
                  {"out", "M.safetensors", "the model file to write", true},
                  {"id", "ID", "the model's id (the architecture's name)"},
                  {"version", "V", "the model's version (imported)"},
                  {"f16", "", "store the weights as float16"}},
                 model_import};
  Command info{"info",
               "a model file's id, parameters, FLOPs and architecture",
               "",
               {{"M.safetensors", "the model file"}},
               {{"size", "WxH", "the input size the FLOPs are counted at (256x192)"}},
               model_info};
  return {"model", "make and inspect model files", "", {}, {}, {}, {init, import, info}};
}

Program camdepth_program() {
  Command devices_command{"devices", "the OpenCL devices, with their indices", "", {},
                          {},        [](const Args&) { return devices(); }};
  return {
      {"camdepth",
       "camera-aware single-view depth: run a model, make and inspect models and data",
       "camdepth runs a CAM-Conv model on the OpenCL devices of this machine (a GPU's "
       "driver, or the CPU through PoCL), without the service. camdepthd is the service, "
       "camdepth-client its client.",
       {},
       {},
       {},
       {devices_command, predict_command(), model_command(), synth_command(), eval_command(),
        consistency_command(), compare_command(), depth_stats_command(), plot_training_command()}},
      "0  ok\n1  runtime failure (device, I/O)\n2  usage or invalid input\n3  invalid model "
      "file",
      1};
}

}  // namespace
}  // namespace camdepth::cli

int main(int argc, char** argv) {
  // OpenCV reads and writes EXR only when asked to, before its first image call.
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  try {
    return camdepth::cli::run_program(camdepth::cli::camdepth_program(), argc, argv);
  } catch (const camdepth::Error& e) {
    std::cerr << "camdepth: " << e.what() << "\n";
    return camdepth::cli::exit_code(e.kind());
  } catch (const std::exception& e) {
    std::cerr << "camdepth: " << e.what() << "\n";
    return 1;
  }
}
