#include "bench/process_memory.h"

#include <fstream>
#include <string>

namespace camdepth::bench {

namespace {

double status_field_mib(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string key;
  double kib = 0;
  while (in >> key) {
    if (key == field + ":") {
      in >> kib;
      return kib / 1024;
    }
    in.ignore(1 << 20, '\n');
  }
  return 0;
}

}  // namespace

double resident_mib() { return status_field_mib("VmRSS"); }
double peak_resident_mib() { return status_field_mib("VmHWM"); }
void reset_peak_resident() { std::ofstream("/proc/self/clear_refs") << "5"; }

}  // namespace camdepth::bench
