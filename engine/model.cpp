#include "engine/model.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <set>

#include "engine/error.h"

namespace camdepth {
namespace {

std::string shape_text(const std::vector<int>& s) {
  std::string out = "[";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + "]";
}

bool is_bn_param(const std::string& name) {
  for (const char* s : {".running_mean", ".running_var"})
    if (name.size() > std::strlen(s) &&
        name.compare(name.size() - std::strlen(s), std::string::npos, s) == 0)
      return true;
  return false;
}

}  // namespace

Model Model::load(const std::string& path) { return from_file(read_safetensors(path), path); }

Model Model::from_file(SafetensorsFile file, const std::string& path) {
  auto bad = [&](const std::string& what) { fail(ErrorKind::kInvalidModel, path + ": " + what); };
  const auto arch_it = file.metadata.find("architecture");
  if (arch_it == file.metadata.end()) bad("no 'architecture' in __metadata__");
  Model m;
  m.path = path;
  try {
    m.arch = Architecture::from_json(nlohmann::json::parse(arch_it->second));
  } catch (const nlohmann::json::exception& e) {
    bad(std::string("architecture metadata is not valid JSON: ") + e.what());
  } catch (const Error& e) {
    bad(e.what());
  }
  Model checked = with_weights(m.arch, std::move(file.tensors), path);
  checked.id = file.metadata.count("id") ? file.metadata["id"] : m.arch.name;
  checked.version = file.metadata.count("version") ? file.metadata["version"] : "0";
  return checked;
}

Model Model::with_weights(const Architecture& arch, std::map<std::string, StoredTensor> tensors,
                          const std::string& path) {
  auto bad = [&](const std::string& what) { fail(ErrorKind::kInvalidModel, path + ": " + what); };
  Model m;
  m.path = path;
  m.arch = arch;
  m.id = arch.name;
  m.version = "0";
  std::set<std::string> expected;
  for (const ParamSpec& spec : parameter_specs(m.arch)) {
    expected.insert(spec.name);
    const auto it = tensors.find(spec.name);
    if (it == tensors.end())
      bad("tensor '" + spec.name + "' " + shape_text(spec.shape) +
          " is missing (the architecture needs it)");
    if (it->second.shape != spec.shape)
      bad("tensor '" + spec.name + "' has shape " + shape_text(it->second.shape) +
          ", the architecture needs " + shape_text(spec.shape));
    if (spec.name.size() > 12 && spec.name.compare(spec.name.size() - 12, 12, ".running_var") == 0)
      for (float v : it->second.values)
        if (v < 0) bad("tensor '" + spec.name + "' holds a negative variance");
  }
  for (const auto& [name, t] : tensors)
    if (!expected.count(name)) bad("tensor '" + name + "' is not used by the architecture");
  m.tensors = std::move(tensors);
  return m;
}

Model Model::random(const Architecture& arch, uint64_t seed) {
  Model m;
  m.arch = arch;
  m.id = arch.name + "-random";
  m.version = "seed-" + std::to_string(seed);
  std::mt19937_64 rng(seed);
  for (const ParamSpec& spec : parameter_specs(arch)) {
    StoredTensor t;
    t.shape = spec.shape;
    size_t count = 1;
    for (int d : spec.shape) count *= size_t(d);
    t.values.resize(count);
    const std::string& n = spec.name;
    auto ends = [&](const char* s) {
      const size_t l = std::strlen(s);
      return n.size() > l && n.compare(n.size() - l, l, s) == 0;
    };
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    if (spec.shape.size() == 4) {
      // He-uniform over the fan-in keeps activations at a stable scale through deep stacks.
      const bool transposed = ends("upconv.weight");
      // A 4x4 stride-2 transposed conv reaches each output through 2x2 taps per input channel.
      const int fan_in =
          transposed ? spec.shape[0] * 4 : spec.shape[1] * spec.shape[2] * spec.shape[3];
      const float bound = std::sqrt(6.f / float(fan_in));
      for (float& v : t.values) v = bound * u(rng);
    } else if (ends(".running_var")) {
      for (float& v : t.values) v = 0.75f + 0.5f * std::abs(u(rng));
    } else if (ends(".running_mean") || ends(".bias")) {
      for (float& v : t.values) v = 0.1f * u(rng);
    } else {  // batch-norm scale
      for (float& v : t.values) v = 0.8f + 0.2f * u(rng);
    }
    m.tensors[n] = std::move(t);
  }
  return m;
}

void Model::save(const std::string& path, bool as_f16) const {
  SafetensorsFile file;
  file.metadata["architecture"] = arch.to_json().dump();
  file.metadata["id"] = id;
  file.metadata["version"] = version;
  file.metadata["format"] = "camdepth";
  file.tensors = tensors;
  write_safetensors(path, file, as_f16);
}

int64_t Model::parameter_count() const {
  int64_t total = 0;
  for (const auto& [name, t] : tensors)
    if (!is_bn_param(name)) total += static_cast<int64_t>(t.values.size());
  return total;
}

std::map<std::string, ConvWeights> Model::folded() const {
  std::map<std::string, ConvWeights> out;
  const int m = arch.size_multiple;
  for (const Node& nd : build_graph(arch, 1, m, m).nodes) {
    if (!has_weights(nd.kind)) continue;
    ConvWeights cw;
    cw.weight = tensors.at(nd.name + ".weight").values;
    if (nd.bn_name.empty()) {
      cw.bias = tensors.at(nd.name + ".bias").values;
    } else {
      // y = gamma * (conv - mean) / sqrt(var + eps) + beta, folded per output channel.
      const auto& gamma = tensors.at(nd.bn_name + ".weight").values;
      const auto& beta = tensors.at(nd.bn_name + ".bias").values;
      const auto& mean = tensors.at(nd.bn_name + ".running_mean").values;
      const auto& var = tensors.at(nd.bn_name + ".running_var").values;
      const size_t per_out = cw.weight.size() / size_t(nd.cout);
      cw.bias.resize(nd.cout);
      for (int co = 0; co < nd.cout; ++co) {
        const float s = gamma[co] / std::sqrt(var[co] + arch.encoder.bn_eps);
        for (size_t i = 0; i < per_out; ++i) cw.weight[co * per_out + i] *= s;
        cw.bias[co] = beta[co] - mean[co] * s;
      }
    }
    out[nd.name] = std::move(cw);
  }
  return out;
}

void load_encoder(Model& m, const std::string& path) {
  const SafetensorsFile f = read_safetensors(path);
  // Classifiers name their layers without a prefix (torchvision's `layer1.0.conv1.weight`,
  // MobileNetV2's `features.3.dw.weight`; their `fc.*` and `classifier.*` ignored); complete
  // depth networks (FastDepth) name them `encoder.*`, beside a `decoder.*` that is not ours.
  auto ours = [](const std::string& name) {
    return is_encoder_tensor(name) ? name : "encoder." + name;
  };
  std::set<std::string> given;
  for (const auto& [name, t] : f.tensors) {
    if (name.rfind("fc.", 0) == 0 || name.rfind("classifier.", 0) == 0 ||
        name.rfind("decoder.", 0) == 0 || name.find("num_batches_tracked") != std::string::npos)
      continue;
    const auto it = m.tensors.find(ours(name));
    if (it == m.tensors.end())
      fail(ErrorKind::kInvalidModel, path + ": tensor '" + name + "' has no place in the encoder");
    if (it->second.shape != t.shape)
      fail(ErrorKind::kInvalidModel,
           path + ": tensor '" + name + "' has the wrong shape for " + ours(name));
    it->second.values = t.values;
    given.insert(ours(name));
  }
  for (const auto& [name, t] : m.tensors)
    if (is_encoder_tensor(name) && !given.count(name))
      fail(ErrorKind::kInvalidModel, path + ": no tensor for the encoder's '" + name + "'");
  if (given.empty()) fail(ErrorKind::kInvalidModel, path + ": no encoder tensors");
}

std::string shipped_model_path() {
  if (const char* env = std::getenv("CAMDEPTH_MODEL"); env && *env) return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share" / "camdepth" / "models" /
                           CAMDEPTH_SHIPPED_MODEL_FILE;
    if (std::filesystem::is_regular_file(installed, ec)) return installed.string();
  }
  return CAMDEPTH_SOURCE_MODEL;
}

}  // namespace camdepth
