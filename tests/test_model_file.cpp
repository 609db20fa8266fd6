// The model loader against valid and malformed safetensors files: each defect is a clear
// error naming the file and, where it applies, the tensor.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/model.h"

namespace camdepth {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

Architecture small_arch() {
  std::ifstream in(std::string(CAMDEPTH_SOURCE_DIR) + "/models/arch/small.json");
  return Architecture::from_json(json::parse(in));
}

struct Raw {
  json header;
  std::string data;
};

class ModelFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("camdepth-model-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    valid_ = (dir_ / "valid.safetensors").string();
    Model::random(small_arch(), 3).save(valid_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Raw read_raw() const {
    std::ifstream in(valid_, std::ios::binary);
    std::string all((std::istreambuf_iterator<char>(in)), {});
    uint64_t len = 0;
    for (int i = 7; i >= 0; --i) len = len << 8 | uint8_t(all[i]);
    return {json::parse(all.substr(8, len)), all.substr(8 + len)};
  }
  std::string write_raw(const std::string& name, const std::string& header, const std::string& data,
                        uint64_t declared_len = UINT64_MAX) const {
    const std::string path = (dir_ / name).string();
    std::ofstream out(path, std::ios::binary);
    const uint64_t len = declared_len == UINT64_MAX ? header.size() : declared_len;
    for (int i = 0; i < 8; ++i) out.put(char((len >> (8 * i)) & 0xff));
    out << header << data;
    return path;
  }
  std::string write_raw(const std::string& name, const Raw& r) const {
    return write_raw(name, r.header.dump(), r.data);
  }
  // The first tensor (in name order) that is not metadata.
  static std::string first_tensor(const Raw& r) {
    for (auto it = r.header.begin(); it != r.header.end(); ++it)
      if (it.key() != "__metadata__") return it.key();
    return "";
  }

  void expect_rejected(const std::string& path, const std::string& needle,
                       ErrorKind kind = ErrorKind::kInvalidModel) {
    try {
      Model::load(path);
      ADD_FAILURE() << path << " loaded; expected an error mentioning '" << needle << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), kind) << e.what();
      const std::string msg = e.what();
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
      EXPECT_NE(msg.find(fs::path(path).filename().string()), std::string::npos)
          << "the error should name the file: " << msg;
    }
  }

  fs::path dir_;
  std::string valid_;
};

TEST_F(ModelFile, ValidFileLoadsAndRoundTripsF16) {
  const Model m = Model::load(valid_);
  EXPECT_EQ(m.arch.name, "camdepth-small");
  EXPECT_GT(m.parameter_count(), 100000);
  const std::string half = (dir_ / "half.safetensors").string();
  m.save(half, /*as_f16=*/true);
  const Model h = Model::load(half);
  for (const auto& [name, t] : m.tensors) {
    const auto& v = h.tensors.at(name).values;
    for (size_t i = 0; i < v.size(); ++i)
      ASSERT_NEAR(v[i], t.values[i], 1e-3 * std::max(1.f, std::abs(t.values[i]))) << name;
  }
}

TEST_F(ModelFile, MissingFile) {
  expect_rejected((dir_ / "nope.safetensors").string(), "cannot open", ErrorKind::kIo);
}

TEST_F(ModelFile, ShorterThanHeaderLength) {
  const std::string path = (dir_ / "five.safetensors").string();
  std::ofstream(path, std::ios::binary) << "abcde";
  expect_rejected(path, "truncated");
}

TEST_F(ModelFile, TruncatedData) {
  Raw r = read_raw();
  r.data.resize(r.data.size() / 2);
  expect_rejected(write_raw("trunc.safetensors", r), "outside the data section");
}

TEST_F(ModelFile, HeaderLengthPastTheEnd) {
  const Raw r = read_raw();
  expect_rejected(write_raw("len.safetensors", r.header.dump(), r.data, 1u << 24), "past the end");
}

TEST_F(ModelFile, InvalidJson) {
  expect_rejected(write_raw("json.safetensors", "{\"a\": [1, 2", ""), "not valid JSON");
  expect_rejected(write_raw("array.safetensors", "[1, 2]", ""), "not a JSON object");
}

TEST_F(ModelFile, OverlappingOffsets) {
  Raw r = read_raw();
  std::vector<std::string> names;
  for (auto it = r.header.begin(); it != r.header.end(); ++it)
    if (it.key() != "__metadata__") names.push_back(it.key());
  // Give the second tensor a range starting inside the first one's (same size, so only the
  // overlap is wrong).
  json& a = r.header[names[0]];
  json& b = r.header[names[1]];
  const uint64_t size_b =
      b["data_offsets"][1].get<uint64_t>() - b["data_offsets"][0].get<uint64_t>();
  const uint64_t start = a["data_offsets"][0].get<uint64_t>() + 4;
  b["data_offsets"] = {start, start + size_b};
  expect_rejected(write_raw("overlap.safetensors", r), "overlap");
}

TEST_F(ModelFile, OutOfRangeOffsets) {
  Raw r = read_raw();
  const std::string t = first_tensor(r);
  r.header[t]["data_offsets"][1] = r.data.size() + 400;
  expect_rejected(write_raw("range.safetensors", r), t);
  r = read_raw();
  r.header[t]["data_offsets"] = {8, 4};
  expect_rejected(write_raw("reversed.safetensors", r), "outside");
}

TEST_F(ModelFile, WrongDtype) {
  Raw r = read_raw();
  const std::string t = first_tensor(r);
  r.header[t]["dtype"] = "I64";
  expect_rejected(write_raw("dtype.safetensors", r), "dtype I64");
}

TEST_F(ModelFile, SizeDisagreesWithShape) {
  Raw r = read_raw();
  const std::string t = first_tensor(r);
  r.header[t]["shape"][0] = r.header[t]["shape"][0].get<int>() + 1;
  expect_rejected(write_raw("shape.safetensors", r), t);
}

TEST_F(ModelFile, MissingTensor) {
  Raw r = read_raw();
  r.header.erase("decoder.level1.head.bias");
  expect_rejected(write_raw("missing.safetensors", r), "'decoder.level1.head.bias'");
}

TEST_F(ModelFile, ExtraTensor) {
  Raw r = read_raw();
  r.header["encoder.fc.weight"] = {
      {"dtype", "F32"}, {"shape", {1}}, {"data_offsets", {r.data.size(), r.data.size() + 4}}};
  r.data += std::string(4, '\0');
  expect_rejected(write_raw("extra.safetensors", r), "'encoder.fc.weight' is not used");
}

TEST_F(ModelFile, WrongShapeForArchitecture) {
  // A self-consistent tensor whose shape the architecture does not expect.
  Model m = Model::load(valid_);
  StoredTensor& t = m.tensors.at("decoder.level1.head.bias");
  t.shape = {3};
  t.values.resize(3);
  const std::string path = (dir_ / "archshape.safetensors").string();
  m.save(path);
  expect_rejected(path, "'decoder.level1.head.bias' has shape [3]");
}

TEST_F(ModelFile, MissingOrBadArchitecture) {
  Raw r = read_raw();
  r.header["__metadata__"].erase("architecture");
  expect_rejected(write_raw("noarch.safetensors", r), "architecture");
  r = read_raw();
  r.header["__metadata__"]["architecture"] = "{\"encoder\": 3}";
  expect_rejected(write_raw("badarch.safetensors", r), "encoder");
}

TEST_F(ModelFile, NonFiniteWeights) {
  Raw r = read_raw();
  const std::string t = first_tensor(r);
  const uint64_t off = r.header[t]["data_offsets"][0].get<uint64_t>();
  const float nan = std::nanf("");
  std::memcpy(&r.data[off], &nan, 4);
  expect_rejected(write_raw("nan.safetensors", r), "NaN");
}

}  // namespace
}  // namespace camdepth
