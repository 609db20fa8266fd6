#include "tests/testutil.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

namespace camdepth::test {

Device& device() {
  static std::unique_ptr<Device> d = [] {
    const char* sel = std::getenv("CAMDEPTH_TEST_DEVICE");
    return Device::open(sel ? sel : "", "");
  }();
  return *d;
}

std::vector<float> random_floats(std::mt19937& rng, size_t n, float lo, float hi) {
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (float& x : v) x = u(rng);
  return v;
}

ref::Tensor random_tensor(std::mt19937& rng, int n, int c, int h, int w) {
  ref::Tensor t(n, c, h, w);
  t.data = random_floats(rng, t.data.size());
  return t;
}

DeviceTensor alloc(int n, int c, int h, int w, Layout layout, int halo, int offset, int total,
                   float fill) {
  DeviceTensor d;
  d.layout = layout;
  d.n = n;
  d.h = h;
  d.w = w;
  d.halo = halo;
  d.span = layout == Layout::kBlocked16 ? (c + 15) / 16 : c;
  d.offset = offset;
  d.total = total > 0 ? total : offset + d.span;
  // Everything starts as NaN, so a kernel that reads what it should not shows up; the halo and
  // the padding lanes are zero, as the executor guarantees.
  std::vector<float> host(d.floats(), fill);
  const size_t pw = size_t(w) + 2 * halo, ph = size_t(h) + 2 * halo;
  const size_t lanes = layout == Layout::kBlocked16 ? 16 : 1;
  for (size_t p = 0; p < size_t(n) * d.total; ++p)
    for (size_t y = 0; y < ph; ++y)
      for (size_t x = 0; x < pw; ++x)
        if (y < size_t(halo) || y >= h + size_t(halo) || x < size_t(halo) || x >= w + size_t(halo))
          for (size_t l = 0; l < lanes; ++l) host[((p * ph + y) * pw + x) * lanes + l] = 0.f;
  d.buffer = cl::Buffer(device().context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR,
                        host.size() * 4, host.data());
  return d;
}

DeviceTensor upload(const ref::Tensor& t, Layout layout, int halo, int offset, int total) {
  DeviceTensor d = alloc(t.n, t.c, t.h, t.w, layout, halo, offset, total, 0.f);
  std::vector<float> host(d.floats(), 0.f);
  device().queue().enqueueReadBuffer(d.buffer, CL_TRUE, 0, host.size() * 4, host.data());
  for (int n = 0; n < t.n; ++n)
    for (int c = 0; c < t.c; ++c)
      for (int y = 0; y < t.h; ++y)
        for (int x = 0; x < t.w; ++x) host[d.index(n, c, y, x)] = t.at(n, c, y, x);
  device().queue().enqueueWriteBuffer(d.buffer, CL_TRUE, 0, host.size() * 4, host.data());
  return d;
}

ref::Tensor download(const DeviceTensor& d, int channels) {
  ref::Tensor t(d.n, channels, d.h, d.w);
  t.data = camdepth::download(device(), d, channels);
  return t;
}

ref::Tensor download(const DeviceTensor& d, const std::vector<int>& map, int channels) {
  const int phys = static_cast<int>(map.size());
  const ref::Tensor raw = download(d, phys);
  ref::Tensor t(d.n, channels, d.h, d.w);
  for (int n = 0; n < d.n; ++n)
    for (int p = 0; p < phys; ++p) {
      if (map[p] < 0) continue;
      for (int y = 0; y < d.h; ++y)
        for (int x = 0; x < d.w; ++x) t.at(n, map[p], y, x) = raw.at(n, p, y, x);
    }
  return t;
}

std::vector<int> identity_channels(int c, Layout layout) {
  std::vector<int> m;
  for (int i = 0; i < c; ++i) m.push_back(i);
  if (layout == Layout::kBlocked16) m.resize((c + 15) / 16 * 16, -1);
  return m;
}

void expect_close(const std::vector<float>& got, const std::vector<float>& want, float atol,
                  float rtol, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  double worst = 0;
  size_t worst_i = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    ASSERT_TRUE(std::isfinite(got[i])) << what << ": non-finite value " << got[i] << " at " << i;
    ASSERT_TRUE(std::isfinite(want[i])) << what << ": reference non-finite at " << i;
    const double e = std::abs(double(got[i]) - want[i]) / (atol + rtol * std::abs(want[i]));
    if (e > worst) {
      worst = e;
      worst_i = i;
    }
  }
  EXPECT_LE(worst, 1.0) << what << ": worst at " << worst_i << ": got " << got[worst_i] << ", want "
                        << want[worst_i] << " (atol " << atol << ", rtol " << rtol << ")";
}

}  // namespace camdepth::test
