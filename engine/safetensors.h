#pragma once
// The safetensors container: an 8-byte little-endian header length, a JSON header that maps
// each tensor name to dtype, shape and byte offsets, then the raw data. camdepth reads F32 and
// F16 tensors and keeps its architecture JSON in the header's "__metadata__".
#include <map>
#include <string>
#include <vector>

namespace camdepth {

struct StoredTensor {
  std::vector<int> shape;
  std::vector<float> values;  // converted to f32 on load
};

struct SafetensorsFile {
  std::map<std::string, std::string> metadata;
  std::map<std::string, StoredTensor> tensors;
};

// Validates the whole container; errors name the file and, where it applies, the tensor.
SafetensorsFile read_safetensors(const std::string& path);
void write_safetensors(const std::string& path, const SafetensorsFile& file, bool as_f16 = false);

float half_to_float(uint16_t h);
uint16_t float_to_half(float f);

}  // namespace camdepth
