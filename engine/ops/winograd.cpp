// Winograd F(2x2, 3x3) convolutions: the weight transform and the three launches of
// kernels/winograd.cl.
#include <algorithm>
#include <array>

#include "engine/error.h"
#include "engine/ops/ops.h"

namespace camdepth {
namespace {

// The output's 2x2 tiles, processed in bands of whole tile rows (DeviceParams).
struct TileGrid {
  int w = 0, h = 0;
  int band_rows = 0;
  int band_padded = 0;  // tiles of a full band, rounded up to whole work-items
};

TileGrid tile_grid(const Device& d, const PackedConv& c, const DeviceTensor& out) {
  TileGrid t;
  t.w = (out.w + 1) / 2;
  t.h = (out.h + 1) / 2;
  // Floats of one tile row in both transformed tensors.
  const size_t row_floats =
      size_t(out.n) * 16 * (c.cin_blocks + c.groups * c.out_per_item) * t.w * 16;
  const size_t budget = size_t(d.params().winograd_band_kib) * 1024 / sizeof(float);
  t.band_rows = budget == 0 ? t.h : int(std::clamp<size_t>(budget / row_floats, 1, t.h));
  const int pix = d.params().conv_pixels;
  t.band_padded = (t.band_rows * t.w + pix - 1) / pix * pix;
  return t;
}

// U = G g G^T for one 3x3 kernel g, G = [1 0 0; 1/2 1/2 1/2; 1/2 -1/2 1/2; 0 0 1].
std::array<double, 16> transform_kernel(const float* g) {
  static const double G[4][3] = {{1, 0, 0}, {.5, .5, .5}, {.5, -.5, .5}, {0, 0, 1}};
  double gg[4][3] = {};  // G g
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) gg[i][j] += G[i][k] * g[k * 3 + j];
  std::array<double, 16> u{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 3; ++k) u[i * 4 + j] += gg[i][k] * G[j][k];
  return u;
}

void require(bool ok, const char* what) {
  if (!ok) fail(ErrorKind::kDevice, std::string("Winograd convolution: ") + what);
}

void enqueue_band(Device& d, const PackedConv& c, const DeviceTensor& in, const DeviceTensor& out,
                  const DeviceTensor* residual, Activation act, float slope,
                  const ConvScratch& scratch, const TileGrid& tiles, int ty0, int rows) {
  const int cout_blocks = c.groups * c.out_per_item;
  const int count = rows * tiles.w, pix = d.params().conv_pixels;
  const int chunks = (count + pix - 1) / pix, per_group = std::min(chunks, 32);
  const cl::NDRange chunk_items(per_group, (chunks + per_group - 1) / per_group);
  cl::Kernel& input = d.kernel("winograd_input_transform");
  int a = 0;
  input.setArg(a++, in.buffer);
  input.setArg(a++, in.total);
  input.setArg(a++, in.h);
  input.setArg(a++, in.w);
  input.setArg(a++, in.halo);
  input.setArg(a++, in.offset);
  input.setArg(a++, c.cin_blocks);
  input.setArg(a++, ty0);
  input.setArg(a++, tiles.w);
  input.setArg(a++, count);
  input.setArg(a++, tiles.band_padded);
  input.setArg(a++, scratch.input);
  d.launch(input, cl::NDRange(chunk_items[0], chunk_items[1], size_t(in.n) * c.cin_blocks));

  cl::Kernel& products = d.kernel("winograd_products_co" + std::to_string(16 * c.out_per_item) +
                                  (c.part_used_edges() ? "_edges" : ""));
  a = 0;
  products.setArg(a++, scratch.input);
  products.setArg(a++, c.cin_blocks);
  products.setArg(a++, count);
  products.setArg(a++, tiles.band_padded);
  products.setArg(a++, c.weights);
  products.setArg(a++, c.groups);
  products.setArg(a++, scratch.products);
  products.setArg(a++, c.first_lanes);
  products.setArg(a++, c.last_lanes);
  d.launch(products, cl::NDRange(chunk_items[0], chunk_items[1], size_t(out.n) * 16 * c.groups));

  cl::Kernel& output = d.kernel("winograd_output_transform");
  const DeviceTensor& r = residual ? *residual : out;
  a = 0;
  output.setArg(a++, scratch.products);
  output.setArg(a++, cout_blocks);
  output.setArg(a++, ty0);
  output.setArg(a++, tiles.band_padded);
  output.setArg(a++, c.bias);
  output.setArg(a++, out.buffer);
  output.setArg(a++, out.total);
  output.setArg(a++, out.h);
  output.setArg(a++, out.w);
  output.setArg(a++, out.halo);
  output.setArg(a++, out.offset);
  output.setArg(a++, r.buffer);
  output.setArg(a++, r.total);
  output.setArg(a++, r.halo);
  output.setArg(a++, r.offset);
  output.setArg(a++, residual ? 1 : 0);
  output.setArg(a++, static_cast<int>(act));
  output.setArg(a++, slope);
  d.launch(output, cl::NDRange(tiles.w, rows, size_t(out.n) * cout_blocks));
}

}  // namespace

PackedConv pack_winograd(Device& d, PackedConv c, const ConvWeights& w,
                         const std::vector<int>& input_channels) {
  const int phys = static_cast<int>(input_channels.size());
  const int cob = c.out_per_item, width = cob * 16;
  c.winograd = true;
  c.cin_blocks = phys / 16;
  // [16 positions][group][cin/16][16 ci][cob*16 co]
  std::vector<float> packed(size_t(16) * c.groups * phys * width, 0.f);
  for (int co = 0; co < c.cout; ++co) {
    const int g = co / width, j = co % width;
    for (int p = 0; p < phys; ++p) {
      const int ci = input_channels[p];
      if (ci < 0) continue;
      const std::array<double, 16> u = transform_kernel(&w.weight[(size_t(co) * c.cin + ci) * 9]);
      for (int pos = 0; pos < 16; ++pos)
        packed[((size_t(pos) * c.groups + g) * phys + p) * width + j] = float(u[pos]);
    }
  }
  c.weights = upload_constant(d, packed);
  c.bias = upload_constant(d, padded_bias(w, c.cout));
  return c;
}

ConvScratchSize conv_scratch_size(const Device& d, const PackedConv& c, const DeviceTensor& out) {
  if (!c.winograd) return {};
  const size_t tiles = size_t(out.n) * 16 * tile_grid(d, c, out).band_padded * 16;
  return {tiles * c.cin_blocks, tiles * c.groups * c.out_per_item};
}

ConvScratch make_conv_scratch(Device& d, ConvScratchSize size) {
  ConvScratch s;
  s.size = size;
  s.input = cl::Buffer(d.context(), CL_MEM_READ_WRITE, std::max<size_t>(size.input_floats, 1) * 4);
  s.products =
      cl::Buffer(d.context(), CL_MEM_READ_WRITE, std::max<size_t>(size.product_floats, 1) * 4);
  return s;
}

void enqueue_winograd(Device& d, const PackedConv& c, const DeviceTensor& in,
                      const DeviceTensor& out, const DeviceTensor* residual, Activation act,
                      float slope, const ConvScratch& scratch) {
  require(in.span == c.cin_blocks, "input channels differ from the packed weights");
  require(in.h == out.h && in.w == out.w, "input and output sizes differ");
  const ConvScratchSize need = conv_scratch_size(d, c, out);
  require(scratch.size.input_floats >= need.input_floats &&
              scratch.size.product_floats >= need.product_floats,
          "scratch buffers too small");
  const TileGrid tiles = tile_grid(d, c, out);
  for (int ty0 = 0; ty0 < tiles.h; ty0 += tiles.band_rows)
    enqueue_band(d, c, in, out, residual, act, slope, scratch, tiles, ty0,
                 std::min(tiles.band_rows, tiles.h - ty0));
}

}  // namespace camdepth
