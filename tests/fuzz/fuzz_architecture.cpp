// Architecture JSON (a model's metadata, camdepth model import --arch): anything either fails
// to parse, is refused with kInvalidModel, or is an architecture whose graph can be built.
#include <nlohmann/json.hpp>

#include "engine/architecture.h"
#include "engine/error.h"
#include "engine/graph.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace camdepth;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(data, data + size);
  } catch (const nlohmann::json::exception&) {
    return 0;
  }
  try {
    const Architecture arch = Architecture::from_json(j);
    parameter_specs(arch);
    // The smallest input a valid architecture must take: one stride-32 cell of 32x32.
    build_graph(arch, 1, 32, 32);
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::kInvalidModel && e.kind() != ErrorKind::kInvalidArgument)
      fuzz::unexpected(std::string("error of another kind: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    fuzz::unexpected(std::string("a JSON exception escaped validation: ") + e.what());
  }
  return 0;
}
