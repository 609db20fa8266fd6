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
#include "tools/camdepth/args.h"
#include "tools/camdepth/commands.h"

namespace camdepth::cli {
namespace {

const char* kUsage = R"(usage:
  camdepth devices
  camdepth predict IMAGE (--f F | --fx FX --fy FY) --cx CX --cy CY --out DIR
                   [--model M] [--device D] [--format exr|png] [--longest-side N]
                   [--size WxH] [--cache-dir DIR] [--outputs NAME,...]
  camdepth model init --arch ARCH.json --seed N --out M.safetensors [--f16]
  camdepth model import WEIGHTS.safetensors --arch ARCH.json --out M.safetensors [--id ID]
                       [--version V] [--f16]
  camdepth model info M.safetensors [--size WxH]
  camdepth synth --out DIR [--scenes N] [--views N] [--seed S] [--sizes WxH,...]
                 [--f MIN,MAX | --hfov MIN,MAX] [--pp JITTER] [--spp N] [--threads N]
                 [--panorama WIDTH] [--close FRACTION] [--furnished FRACTION]
                 [--room kitchen|living-room|bedroom|office|bathroom|corridor] [--no-photos]
                 [--depth-exr] [--no-depth-png] [--sheet FILE.png]
  camdepth eval --model M --data KIND:PATH [--preset nyu|kitti|none] [--min-depth A]
                [--max-depth B] [--crop none|eigen|garg] [--limit N] [--device D]
                [--longest-side N] [--constant-depth M] [--json F] [--markdown F]
  camdepth consistency --model M --data KIND:PATH [--limit N] [--min-depth A] [--max-depth B]
                       [--device D] [--json F] [--markdown F]
  camdepth compare INVERSE_DEPTH.exr --reference DISPARITY.png
  camdepth depth-stats --data [NAME=]KIND:PATH [--data ...] [--limit N] [--min-depth A]
                       [--max-depth B] [--plot FILE.png] [--json F] [--markdown F] [--title T]
  camdepth plot-training --log RUN/log.jsonl [--log ...] [--label NAME ...] --out FILE.png
                         [--smooth N] [--title T]
)";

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
  a.only({"f", "fx", "fy", "cx", "cy", "out", "model", "device", "format", "longest-side", "size",
          "cache-dir", "outputs"});
  if (a.positional.size() != 1) throw UsageError("predict takes exactly one IMAGE");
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
  a.only({"arch", "seed", "out"});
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
// layers) wrapped with an architecture into a camdepth model file.
int model_import(const Args& a) {
  a.only({"arch", "out", "id", "version"});
  if (a.positional.size() != 1) throw UsageError("model import takes one weight file");
  const std::string in = a.positional[0];
  const Architecture arch = Architecture::from_json(read_json_file(a.need("arch")));
  Model m = Model::with_weights(arch, read_safetensors(in).tensors, in);
  m.id = a.get("id", arch.name);
  m.version = a.get("version", "imported");
  m.save(a.need("out"), a.flag("f16"));
  std::cout << "wrote " << a.need("out") << ": " << m.id << " (" << arch.name << "), "
            << m.parameter_count() << " parameters from " << in << "\n";
  return 0;
}

int model_info(const Args& a) {
  a.only({"size"});
  if (a.positional.size() != 1) throw UsageError("model info takes one model file");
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

int run(int argc, char** argv) {
  if (argc < 2) throw UsageError("no command");
  const std::string cmd = argv[1];
  if (cmd == "devices") {
    if (argc > 2) throw UsageError("devices takes no arguments");
    return devices();
  }
  if (cmd == "predict") return predict(Args(argc, argv, 2, {}));
  if (cmd == "synth") return synth(Args(argc, argv, 2, {"depth-exr", "no-depth-png", "no-photos"}));
  if (cmd == "eval") return eval(Args(argc, argv, 2, {}));
  if (cmd == "consistency") return consistency(Args(argc, argv, 2, {}));
  if (cmd == "depth-stats") return depth_stats(Args(argc, argv, 2, {}));
  if (cmd == "plot-training") return plot_training(Args(argc, argv, 2, {}));
  if (cmd == "compare") return compare(Args(argc, argv, 2, {}));
  if (cmd == "model" && argc >= 3 && std::string(argv[2]) == "init")
    return model_init(Args(argc, argv, 3, {"f16"}));
  if (cmd == "model" && argc >= 3 && std::string(argv[2]) == "import")
    return model_import(Args(argc, argv, 3, {"f16"}));
  if (cmd == "model" && argc >= 3 && std::string(argv[2]) == "info")
    return model_info(Args(argc, argv, 3, {}));
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::cout << kUsage;
    return 0;
  }
  throw UsageError("unknown command '" + cmd + "'");
}

}  // namespace
}  // namespace camdepth::cli

int main(int argc, char** argv) {
  // OpenCV reads and writes EXR only when asked to, before its first image call.
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  try {
    return camdepth::cli::run(argc, argv);
  } catch (const camdepth::cli::UsageError& e) {
    std::cerr << "camdepth: " << e.what() << "\n" << camdepth::cli::kUsage;
    return 2;
  } catch (const camdepth::Error& e) {
    std::cerr << "camdepth: " << e.what() << "\n";
    return camdepth::cli::exit_code(e.kind());
  } catch (const std::exception& e) {
    std::cerr << "camdepth: " << e.what() << "\n";
    return 1;
  }
}
