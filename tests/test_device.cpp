// Device listing and selection, and the kernel binary cache.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include "engine/device.h"
#include "engine/error.h"

namespace camdepth {
namespace {

namespace fs = std::filesystem;

TEST(Devices, ListsAtLeastOneAndSelectsByIndexAndName) {
  const auto list = list_devices();
  ASSERT_FALSE(list.empty());
  const auto by_index = Device::open("0", "");
  EXPECT_EQ(by_index->info().name, list[0].name);
  const std::string part = list[0].name.substr(0, std::min<size_t>(6, list[0].name.size()));
  EXPECT_EQ(Device::open(part, "")->info().name, list[0].name);
  EXPECT_FALSE(Device::open("", "")->params().row.empty());
}

TEST(Devices, UnknownSelectionIsAClearError) {
  try {
    Device::open("no-such-device-xyz", "");
    FAIL() << "opened a device that does not exist";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kDevice);
    EXPECT_NE(std::string(e.what()).find("no-such-device-xyz"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Device::open("999", ""), Error);
}

TEST(Devices, KernelBinariesAreCachedPerDevice) {
  const fs::path dir = fs::temp_directory_path() / ("camdepth-cache-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto cold = Device::open("", dir.string());
  EXPECT_FALSE(cold->built_from_cache());
  size_t binaries = 0;
  for (const auto& e : fs::directory_iterator(dir)) binaries += e.path().extension() == ".bin";
  EXPECT_GE(binaries, 6u) << "one binary per kernel family";
  const auto warm = Device::open("", dir.string());
  EXPECT_TRUE(warm->built_from_cache());
  // A truncated and a corrupted entry are rebuilt, never handed to the driver; two families
  // only, since every rebuilt family costs a full compile.
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".bin") entries.push_back(e.path());
  fs::resize_file(entries[0], fs::file_size(entries[0]) / 2);
  {
    std::fstream f(entries[1], std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.write("garbage!", 8);
  }
  const auto rebuilt = Device::open("", dir.string());
  EXPECT_FALSE(rebuilt->built_from_cache());
  EXPECT_TRUE(Device::open("", dir.string())->built_from_cache());
  fs::remove_all(dir);
}

TEST(Devices, CacheLocationFollowsXdg) {
  EXPECT_EQ(kernel_cache_dir("/x/y"), "/x/y");
  setenv("CAMDEPTH_CACHE_DIR", "/tmp/camdepth-explicit", 1);
  EXPECT_EQ(kernel_cache_dir(""), "/tmp/camdepth-explicit");
  unsetenv("CAMDEPTH_CACHE_DIR");
  setenv("XDG_CACHE_HOME", "/tmp/xdg", 1);
  EXPECT_EQ(kernel_cache_dir(""), "/tmp/xdg/camdepth/kernels");
  unsetenv("XDG_CACHE_HOME");
}

}  // namespace
}  // namespace camdepth
