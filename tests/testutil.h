#pragma once
// Helpers shared by the tests: one device for the whole test binary, random data with fixed
// seeds, moving reference tensors to and from device layouts, and comparisons that print
// every parameter on failure.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "engine/device.h"
#include "engine/ops/ops.h"
#include "engine/reference_ops.h"

namespace camdepth::test {

Device& device();  // opened once; CAMDEPTH_TEST_DEVICE selects it

std::vector<float> random_floats(std::mt19937& rng, size_t n, float lo = -1.f, float hi = 1.f);
ref::Tensor random_tensor(std::mt19937& rng, int n, int c, int h, int w);

// A device tensor holding `t` in the given layout, `halo` pixels of zero border, its
// channels starting at `offset` (blocks or channels) of `total` (0: just enough).
DeviceTensor upload(const ref::Tensor& t, Layout layout, int halo, int offset = 0, int total = 0);
DeviceTensor alloc(int n, int c, int h, int w, Layout layout, int halo, int offset = 0,
                   int total = 0, float fill = std::nanf(""));
ref::Tensor download(const DeviceTensor& d, int channels);
// The same for a tensor whose physical channel i holds logical channel map[i] (or padding).
ref::Tensor download(const DeviceTensor& d, const std::vector<int>& map, int channels);

// Identity channel map for a single-segment view of c channels (padded to 16 when blocked).
std::vector<int> identity_channels(int c, Layout layout);

// Max |a-b| / (atol + rtol*|b|) must be <= 1; fails on NaN/Inf. `what` names the case.
void expect_close(const std::vector<float>& got, const std::vector<float>& want, float atol,
                  float rtol, const std::string& what);

}  // namespace camdepth::test
