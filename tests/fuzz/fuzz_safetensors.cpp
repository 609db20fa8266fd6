// Model files: the safetensors container, its __metadata__ architecture and the tensors
// checked against it. Anything is a model or a kInvalidModel/kIo error naming the file.
#include "engine/error.h"
#include "engine/model.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace camdepth;
  const std::string path = fuzz::as_file(data, size, ".safetensors");
  try {
    const Model m = Model::load(path);
    if (m.parameter_count() <= 0) fuzz::unexpected("a model without parameters loaded");
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::kInvalidModel && e.kind() != ErrorKind::kIo)
      fuzz::unexpected(std::string("error of another kind: ") + e.what());
  }
  return 0;
}
