#include "engine/faults.h"

#include <CL/cl.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "engine/error.h"

namespace camdepth {

std::shared_ptr<FaultPlan> FaultPlan::parse(const std::string& spec) {
  auto plan = std::make_shared<FaultPlan>();
  std::stringstream items(spec);
  for (std::string item; std::getline(items, item, ',');) {
    const size_t at = item.find('@');
    const std::string name = item.substr(0, at);
    char* end = nullptr;
    const long long n = at == std::string::npos ? 0 : std::strtoll(item.c_str() + at + 1, &end, 10);
    const bool known = name == "build" || name == "enqueue" || name == "oom" || name == "lost";
    if (!known || n < 1 || !end || *end != '\0')
      fail(ErrorKind::kInvalidArgument,
           "fault '" + item + "': expected build@N, enqueue@N, oom@N or lost@N with N >= 1");
    const Kind kind = name == "build"     ? Kind::kBuild
                      : name == "enqueue" ? Kind::kEnqueue
                      : name == "oom"     ? Kind::kOom
                                          : Kind::kLost;
    plan->faults_.push_back({kind, n});
  }
  return plan;
}

int FaultPlan::on_create() {
  std::lock_guard<std::mutex> lock(mutex_);
  const long long n = ++creations_;
  for (const Fault& f : faults_)
    if (f.kind == Kind::kBuild && f.at == n)
      fail(ErrorKind::kDevice, "building the kernels failed: injected fault build@" +
                                   std::to_string(n) + " (" +
                                   std::to_string(CL_BUILD_PROGRAM_FAILURE) + ")");
  return static_cast<int>(n);
}

int FaultPlan::on_run(int generation) {
  std::lock_guard<std::mutex> lock(mutex_);
  const long long n = ++runs_;
  for (const Fault& f : faults_) {
    if (f.at != n) continue;
    if (f.kind == Kind::kEnqueue) return CL_OUT_OF_RESOURCES;
    if (f.kind == Kind::kOom) return CL_MEM_OBJECT_ALLOCATION_FAILURE;
    if (f.kind == Kind::kLost)
      lost_up_to_generation_ = std::max(lost_up_to_generation_, generation);
  }
  return generation <= lost_up_to_generation_ ? CL_DEVICE_NOT_AVAILABLE : 0;
}

}  // namespace camdepth
