#include "engine/device.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/error.h"
#include "engine/hash.h"
#include "engine/kernel_sources.h"

namespace camdepth {
namespace fs = std::filesystem;
namespace {

const char* kNoPlatformHelp =
    "no OpenCL platform found. Install an OpenCL driver: for the CPU, "
    "`apt-get install pocl-opencl-icd`; for a GPU, its vendor's OpenCL ICD. `clinfo` lists "
    "what the ICD loader sees.";

std::string type_name(unsigned long t) {
  if (t & CL_DEVICE_TYPE_GPU) return "gpu";
  if (t & CL_DEVICE_TYPE_ACCELERATOR) return "accelerator";
  if (t & CL_DEVICE_TYPE_CPU) return "cpu";
  return "other";
}

// PoCL keeps its own cache of per-work-group-size kernels; point it next to ours so that a
// warm cache also skips those compiles. Must happen before the first platform query.
void configure_driver_cache(const std::string& cache_dir) {
  if (cache_dir.empty() || std::getenv("POCL_CACHE_DIR")) return;
  const std::string pocl = (fs::path(cache_dir) / "pocl").string();
  std::error_code ec;
  fs::create_directories(pocl, ec);
  if (!ec) setenv("POCL_CACHE_DIR", pocl.c_str(), 0);
}

std::vector<std::pair<cl::Platform, cl::Device>> all_devices() {
  std::vector<cl::Platform> platforms;
  try {
    cl::Platform::get(&platforms);
  } catch (const cl::Error&) {
    fail(ErrorKind::kDevice, kNoPlatformHelp);
  }
  std::vector<std::pair<cl::Platform, cl::Device>> out;
  for (auto& p : platforms) {
    std::vector<cl::Device> devices;
    try {
      p.getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const cl::Error&) {
      continue;  // a platform with no devices
    }
    for (auto& d : devices) out.emplace_back(p, d);
  }
  if (out.empty()) fail(ErrorKind::kDevice, kNoPlatformHelp);
  return out;
}

DeviceInfo describe(int index, const cl::Platform& p, const cl::Device& d) {
  DeviceInfo i;
  i.index = index;
  i.name = d.getInfo<CL_DEVICE_NAME>();
  i.vendor = d.getInfo<CL_DEVICE_VENDOR>();
  i.driver_version = d.getInfo<CL_DRIVER_VERSION>();
  i.platform = p.getInfo<CL_PLATFORM_NAME>();
  i.platform_version = p.getInfo<CL_PLATFORM_VERSION>();
  i.type = d.getInfo<CL_DEVICE_TYPE>();
  i.type_name = type_name(i.type);
  i.global_memory = d.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
  i.compute_units = static_cast<int>(d.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>());
  return i;
}

int preference(unsigned long t) {
  if (t & CL_DEVICE_TYPE_GPU) return 0;
  if (t & CL_DEVICE_TYPE_ACCELERATOR) return 1;
  if (t & CL_DEVICE_TYPE_CPU) return 2;
  return 3;
}

std::string hex(uint64_t v) {
  std::ostringstream o;
  o << std::hex << v;
  return o.str();
}

// Cache entries carry a header (magic, length, checksum) that is checked before the driver
// sees the binary: some drivers (PoCL) abort the process on a corrupt one.
constexpr char kCacheMagic[8] = {'C', 'D', 'K', 'B', 'I', 'N', '0', '1'};

bool read_cached_binary(const fs::path& p, std::vector<unsigned char>& out) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return false;
  std::vector<unsigned char> all((std::istreambuf_iterator<char>(in)), {});
  const size_t header = sizeof kCacheMagic + 16;
  if (all.size() <= header || std::memcmp(all.data(), kCacheMagic, sizeof kCacheMagic) != 0)
    return false;
  uint64_t length = 0, checksum = 0;
  std::memcpy(&length, all.data() + 8, 8);
  std::memcpy(&checksum, all.data() + 16, 8);
  if (length != all.size() - header) return false;
  out.assign(all.begin() + header, all.end());
  return fnv1a(std::string(out.begin(), out.end())) == checksum;
}

std::vector<unsigned char> with_cache_header(const std::vector<unsigned char>& binary) {
  std::vector<unsigned char> out(kCacheMagic, kCacheMagic + sizeof kCacheMagic);
  const uint64_t length = binary.size();
  const uint64_t checksum = fnv1a(std::string(binary.begin(), binary.end()));
  out.resize(24);
  std::memcpy(out.data() + 8, &length, 8);
  std::memcpy(out.data() + 16, &checksum, 8);
  out.insert(out.end(), binary.begin(), binary.end());
  return out;
}

void write_file_atomically(const fs::path& p, const std::vector<unsigned char>& data) {
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  if (ec) return;  // the cache is an optimization; a read-only disk only costs time
  const fs::path tmp = p.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return;
    out.write(reinterpret_cast<const char*>(data.data()),
              static_cast<std::streamsize>(data.size()));
    if (!out) return;
  }
  fs::rename(tmp, p, ec);
  if (ec) fs::remove(tmp, ec);
}

}  // namespace

std::string kernel_cache_dir(const std::string& configured) {
  if (!configured.empty()) return configured;
  if (const char* d = std::getenv("CAMDEPTH_CACHE_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
    return (fs::path(x) / "camdepth" / "kernels").string();
  if (const char* h = std::getenv("HOME"); h && *h)
    return (fs::path(h) / ".cache" / "camdepth" / "kernels").string();
  return "";
}

std::vector<DeviceInfo> list_devices() {
  configure_driver_cache(kernel_cache_dir(""));
  std::vector<DeviceInfo> out;
  const auto all = all_devices();
  for (size_t i = 0; i < all.size(); ++i)
    out.push_back(describe(static_cast<int>(i), all[i].first, all[i].second));
  return out;
}

std::unique_ptr<Device> Device::open(const std::string& selector, const std::string& cache_dir) {
  const std::string cache = kernel_cache_dir(cache_dir);
  configure_driver_cache(cache);
  const auto all = all_devices();
  int chosen = -1;
  if (selector.empty()) {
    for (size_t i = 0; i < all.size(); ++i)
      if (chosen < 0 || preference(all[i].second.getInfo<CL_DEVICE_TYPE>()) <
                            preference(all[chosen].second.getInfo<CL_DEVICE_TYPE>()))
        chosen = static_cast<int>(i);
  } else if (selector.find_first_not_of("0123456789") == std::string::npos) {
    chosen = std::stoi(selector);
    if (chosen >= static_cast<int>(all.size()))
      fail(ErrorKind::kDevice, "device index " + selector + " does not exist; there are " +
                                   std::to_string(all.size()) + " (see `camdepth devices`)");
  } else {
    for (size_t i = 0; i < all.size() && chosen < 0; ++i)
      if (all[i].second.getInfo<CL_DEVICE_NAME>().find(selector) != std::string::npos)
        chosen = static_cast<int>(i);
    if (chosen < 0)
      fail(ErrorKind::kDevice,
           "no OpenCL device name contains '" + selector + "' (see `camdepth devices`)");
  }
  std::unique_ptr<Device> d(new Device());
  d->info_ = describe(chosen, all[chosen].first, all[chosen].second);
  d->params_ = device_params(d->info_.type, d->info_.vendor, d->info_.name);
  d->device_ = all[chosen].second;
  try {
    d->context_ = cl::Context(d->device_);
    d->queue_ = cl::CommandQueue(d->context_, d->device_);
    d->build_programs(cache);
  } catch (const cl::Error& e) {
    fail(ErrorKind::kDevice, "OpenCL error on " + d->info_.name + ": " + e.what() + " (" +
                                 std::to_string(e.err()) + ")");
  }
  return d;
}

void Device::build_programs(const std::string& cache_dir) {
  const auto start = std::chrono::steady_clock::now();
  const std::string options = params_.build_options();
  const auto& sources = kernel_sources();
  const std::string& common = sources.at("common");
  for (const auto& [family, text] : sources) {
    if (family == "common") continue;
    const std::string source = common + "\n" + text;
    const std::string key = hex(fnv1a(info_.platform_version + "|" + info_.name + "|" +
                                      info_.driver_version + "|" + options + "|" + source));
    const fs::path cached =
        cache_dir.empty() ? fs::path() : fs::path(cache_dir) / (family + "-" + key + ".bin");
    cl::Program program;
    bool built = false;
    std::vector<unsigned char> binary;
    if (!cache_dir.empty() && read_cached_binary(cached, binary)) {
      try {
        program = cl::Program(context_, {device_}, cl::Program::Binaries{binary});
        program.build({device_}, options.c_str());
        built = true;
      } catch (const cl::Error&) {
        built = false;  // stale or foreign binary: rebuild from source below
      }
    }
    if (!built) {
      from_cache_ = false;
      program = cl::Program(context_, source);
      try {
        program.build({device_}, options.c_str());
      } catch (const cl::Error&) {
        fail(ErrorKind::kDevice, "kernel family '" + family + "' failed to build on " + info_.name +
                                     ":\n" + program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_));
      }
      if (std::getenv("CAMDEPTH_PRINT_BUILD_LOG"))  // for kernel development
        std::fprintf(stderr, "[%s]\n%s\n", family.c_str(),
                     program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_).c_str());
      if (!cache_dir.empty()) {
        const auto binaries = program.getInfo<CL_PROGRAM_BINARIES>();
        if (!binaries.empty()) write_file_atomically(cached, with_cache_header(binaries[0]));
      }
    }
    std::vector<cl::Kernel> ks;
    program.createKernels(&ks);
    for (auto& k : ks) kernels_[k.getInfo<CL_KERNEL_FUNCTION_NAME>()] = k;
    programs_.push_back(program);
  }
  build_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

cl::Kernel& Device::kernel(const std::string& name) {
  const auto it = kernels_.find(name);
  if (it == kernels_.end()) fail(ErrorKind::kDevice, "no kernel named " + name);
  return it->second;
}

void Device::launch(cl::Kernel& k, const cl::NDRange& global) {
  cl::NDRange local = cl::NullRange;
  const size_t kernel_max = k.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(device_);
  if (params_.row_work_groups && global.dimensions() >= 1 &&
      global[0] <= std::min<size_t>(kernel_max, 1024))
    local = global.dimensions() == 3
                ? cl::NDRange(global[0], 1, 1)
                : (global.dimensions() == 2 ? cl::NDRange(global[0], 1) : cl::NDRange(global[0]));
  queue_.enqueueNDRangeKernel(k, cl::NullRange, global, local);
}

}  // namespace camdepth
