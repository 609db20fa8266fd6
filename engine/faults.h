#pragma once
// Device failures injected on purpose, so that what runs the engine (camdepthd's workers) can
// be tested against them without a broken GPU. A plan is a comma-separated list:
//   build@N    the N-th engine created with this plan fails as a kernel build would
//   enqueue@N  the N-th run fails as an enqueue would (CL_OUT_OF_RESOURCES), once
//   oom@N      the N-th run fails as an allocation would (CL_MEM_OBJECT_ALLOCATION_FAILURE), once
//   lost@N     from the N-th run on, the engine that ran it fails every run
//              (CL_DEVICE_NOT_AVAILABLE), as a lost device does, until it is created anew
// Runs and creations are counted over every engine sharing the plan (1-based).
//
// Thread-safety: every method may be called from any thread.
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace camdepth {

class FaultPlan {
 public:
  // Throws Error(kInvalidArgument) naming the item it cannot read.
  static std::shared_ptr<FaultPlan> parse(const std::string& spec);

  // At an engine's creation: its generation, or Error(kDevice) for an injected build failure.
  int on_create();
  // Before a run of the engine of `generation`: 0, or the OpenCL error code to fail with.
  int on_run(int generation);

 private:
  enum class Kind { kBuild, kEnqueue, kOom, kLost };
  struct Fault {
    Kind kind;
    long long at;
  };
  std::mutex mutex_;
  std::vector<Fault> faults_;
  long long creations_ = 0, runs_ = 0;
  int lost_up_to_generation_ = 0;  // engines of this generation and older have lost their device
};

}  // namespace camdepth
