// The wire pieces shared by the daemon and the client: base64 and the lifting of large "data"
// members out of JSON text.
#include <gtest/gtest.h>

#include <random>

#include "proto/wire.h"

namespace camdepth::proto {
namespace {

TEST(Base64, RoundTripsEveryLengthAndByte) {
  std::mt19937 rng(7);
  for (size_t n = 0; n < 70; ++n) {
    std::string bytes(n, '\0');
    for (char& c : bytes) c = static_cast<char>(rng() & 0xFF);
    const std::string text = base64_encode(bytes);
    EXPECT_EQ(text.size() % 4, 0u);
    EXPECT_EQ(base64_decode(text), bytes) << n;
  }
  EXPECT_EQ(base64_encode("Man"), "TWFu");
  EXPECT_EQ(base64_encode("Ma"), "TWE=");
  EXPECT_EQ(base64_decode("TW\nE="), "Ma");
  EXPECT_EQ(base64_decode("TWE"), "Ma");  // padding is optional
}

TEST(Base64, RefusesWhatIsNotBase64) {
  for (const char* bad : {"@@@@", "TWE=TWE=", "T", "TWFu===", "TW-u"})
    EXPECT_FALSE(base64_decode(bad).has_value()) << bad;
}

TEST(LiftDataMembers, TakesEveryDataValueOutAndLeavesValidJson) {
  const nlohmann::json meta = {{"format", "exr"}, {"width", 3}};
  std::string text = "{\"request_id\":\"say \\\"data\\\":\\\"x\\\"\",\"outputs\":{\"a\":";
  const size_t before = text.size();
  append_object_with_data(text, meta, "ABC");
  EXPECT_EQ(text.size() - before, object_with_data_size(meta, 3));
  text += ",\"b\": {\"data\" : \"REVG\"}}}";
  const std::vector<std::string> values = lift_data_members(text);
  ASSERT_EQ(values, (std::vector<std::string>{"QUJD", "REVG"}));
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["outputs"]["a"]["data"], "#0");
  EXPECT_EQ(j["outputs"]["a"]["width"], 3);
  EXPECT_EQ(j["outputs"]["b"]["data"], "#1");
  EXPECT_EQ(j["request_id"], "say \"data\":\"x\"");  // inside a string: left alone
}

TEST(LiftDataMembers, LeavesValuesWithEscapesAndNonStrings) {
  std::string text = R"({"data":"a\"b","x":{"data":5}})";
  const std::string before = text;
  EXPECT_TRUE(lift_data_members(text).empty());
  EXPECT_EQ(text, before);
}

}  // namespace
}  // namespace camdepth::proto
