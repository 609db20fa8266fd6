// FaultPlan: the engine's injected device failures, counted as documented in engine/faults.h.
#include <CL/cl.h>
#include <gtest/gtest.h>

#include "engine/error.h"
#include "engine/faults.h"

namespace camdepth {
namespace {

TEST(FaultPlan, RefusesWhatItCannotRead) {
  for (const char* bad : {"crash@1", "enqueue", "enqueue@0", "oom@x", "lost@2x", "build@-1"}) {
    try {
      FaultPlan::parse(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
}

TEST(FaultPlan, FailsTheCountedRunsAndCreations) {
  auto plan = FaultPlan::parse("enqueue@2,oom@3,build@2");
  const int first = plan->on_create();
  EXPECT_EQ(plan->on_run(first), 0);
  EXPECT_EQ(plan->on_run(first), CL_OUT_OF_RESOURCES);
  EXPECT_EQ(plan->on_run(first), CL_MEM_OBJECT_ALLOCATION_FAILURE);
  EXPECT_EQ(plan->on_run(first), 0);  // each once
  EXPECT_THROW(plan->on_create(), Error);
  EXPECT_GT(plan->on_create(), first);
}

TEST(FaultPlan, ALostDeviceStaysLostUntilAnEngineIsCreatedAnew) {
  auto plan = FaultPlan::parse("lost@2");
  const int old_engine = plan->on_create();
  EXPECT_EQ(plan->on_run(old_engine), 0);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(plan->on_run(old_engine), CL_DEVICE_NOT_AVAILABLE);
  const int fresh = plan->on_create();
  EXPECT_EQ(plan->on_run(fresh), 0);
  EXPECT_EQ(plan->on_run(old_engine), CL_DEVICE_NOT_AVAILABLE);
}

}  // namespace
}  // namespace camdepth
