#pragma once
// Command-line arguments of the camdepth command: positional arguments, then --key value
// options and --flags. Errors are UsageError (exit code 2).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/error.h"

namespace camdepth::cli {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// --key value options after the positional arguments.
struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> options;                // the last value of each option
  std::map<std::string, std::vector<std::string>> repeated;  // every value, in order
  std::vector<std::string> flags;

  Args(int argc, char** argv, int first, const std::vector<std::string>& flag_names) {
    for (int i = first; i < argc; ++i) {
      const std::string a = argv[i];
      if (a.rfind("--", 0) != 0) {
        positional.push_back(a);
        continue;
      }
      const std::string key = a.substr(2);
      if (std::find(flag_names.begin(), flag_names.end(), key) != flag_names.end()) {
        flags.push_back(key);
        continue;
      }
      if (i + 1 >= argc) throw UsageError("--" + key + " needs a value");
      options[key] = argv[++i];
      repeated[key].push_back(options[key]);
    }
  }
  bool has(const std::string& k) const { return options.count(k) > 0; }
  bool flag(const std::string& k) const {
    return std::find(flags.begin(), flags.end(), k) != flags.end();
  }
  std::string get(const std::string& k, const std::string& fallback = "") const {
    const auto it = options.find(k);
    return it == options.end() ? fallback : it->second;
  }
  std::string need(const std::string& k) const {
    if (!has(k)) throw UsageError("--" + k + " is required");
    return options.at(k);
  }
  std::vector<std::string> all(const std::string& k) const {
    const auto it = repeated.find(k);
    return it == repeated.end() ? std::vector<std::string>{} : it->second;
  }
  double number(const std::string& k) const {
    const std::string v = need(k);
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (end == v.c_str() || *end != '\0' || !std::isfinite(d))
      throw UsageError("--" + k + " is not a finite number: " + v);
    return d;
  }
  int integer(const std::string& k, int lo, int hi) const {
    const double d = number(k);
    if (d != std::floor(d) || d < lo || d > hi)
      throw UsageError("--" + k + " must be an integer in [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]");
    return static_cast<int>(d);
  }
  // --f F (fx = fy) or --fx FX --fy FY, then --cx CX --cy CY: {fx, fy, cx, cy} in pixels.
  std::array<double, 4> intrinsics() const {
    double fx = 0, fy = 0;
    if (has("f")) {
      if (has("fx") || has("fy")) throw UsageError("give --f or --fx/--fy, not both");
      fx = fy = number("f");
    } else {
      if (!has("fx") || !has("fy")) throw UsageError("--f (or --fx and --fy) is required");
      fx = number("fx");
      fy = number("fy");
    }
    return {fx, fy, number("cx"), number("cy")};
  }
  void only(const std::vector<std::string>& allowed) const {
    for (const auto& [k, v] : options)
      if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
        throw UsageError("unknown option --" + k);
  }
};

// The exit code of an engine error, the same for every command: 2 invalid input, 3 invalid
// model file, 1 anything else (device, I/O).
inline int exit_code(ErrorKind kind) {
  return kind == ErrorKind::kInvalidArgument ? 2 : kind == ErrorKind::kInvalidModel ? 3 : 1;
}

}  // namespace camdepth::cli
