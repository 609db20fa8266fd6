#include "engine/ops/op.h"
#include "engine/ops/ops.h"

namespace camdepth {

namespace {

// Must match STATISTICS_GROUP in kernels/convert.cl.
constexpr int kStatisticsGroup = 64;

cl_float4 luma_argument(const Architecture& arch) {
  if (arch.input_colour != InputColour::kLuma) return {{0.f, 0.f, 0.f, 0.f}};
  return {{kLumaWeights[0], kLumaWeights[1], kLumaWeights[2], 1.f}};
}

}  // namespace

void enqueue_input_convert(Device& d, const cl::Buffer& rgb, int valid_w, int valid_h,
                           const Architecture& arch, const DeviceTensor& out,
                           const cl::Buffer& scratch) {
  const cl_float4 luma = luma_argument(arch);
  const auto& z = arch.input_standardization;
  if (z) {
    cl::Kernel& stats = d.kernel("input_statistics");
    int a = 0;
    stats.setArg(a++, rgb);
    stats.setArg(a++, valid_w);
    stats.setArg(a++, valid_h);
    stats.setArg(a++, luma);
    stats.setArg(a++, cl_float2{{z->mean, z->std}});
    stats.setArg(a++, kMinStandardizedSpread);
    stats.setArg(a++, scratch);
    d.queue().enqueueNDRangeKernel(stats, cl::NullRange, cl::NDRange(kStatisticsGroup, out.n),
                                   cl::NDRange(kStatisticsGroup, 1));
  }
  cl::Kernel& k = d.kernel("input_convert");
  const cl_float4 mean = {{arch.input_mean[0], arch.input_mean[1], arch.input_mean[2], 0.f}};
  const cl_float4 inv_std = {
      {1.f / arch.input_std[0], 1.f / arch.input_std[1], 1.f / arch.input_std[2], 0.f}};
  int a = 0;
  k.setArg(a++, rgb);
  k.setArg(a++, valid_w);
  k.setArg(a++, valid_h);
  k.setArg(a++, luma);
  if (z)
    k.setArg(a++, scratch);
  else
    k.setArg(a++, sizeof(cl_mem), nullptr);  // a null pointer: no standardization
  k.setArg(a++, mean);
  k.setArg(a++, inv_std);
  k.setArg(a++, out.buffer);
  k.setArg(a++, out.total);
  k.setArg(a++, out.h);
  k.setArg(a++, out.w);
  k.setArg(a++, out.halo);
  k.setArg(a++, out.offset);
  d.launch(k, cl::NDRange(out.w, out.h, out.n));
}

void enqueue_sample_output(Device& d, const DeviceTensor& src, int n, int c0, int channels,
                           float scale_x, float scale_y, bool normalize, bool interleaved,
                           const cl::Buffer& dst, int out_w, int out_h) {
  cl::Kernel& k = d.kernel("sample_output");
  int a = 0;
  k.setArg(a++, src.buffer);
  k.setArg(a++, src.total);
  k.setArg(a++, src.h);
  k.setArg(a++, src.w);
  k.setArg(a++, src.halo);
  k.setArg(a++, src.offset + c0);
  k.setArg(a++, n);
  k.setArg(a++, channels);
  k.setArg(a++, scale_x);
  k.setArg(a++, scale_y);
  k.setArg(a++, normalize ? 1 : 0);
  k.setArg(a++, interleaved ? 1 : 0);
  k.setArg(a++, dst);
  k.setArg(a++, out_w);
  k.setArg(a++, out_h);
  d.launch(k, cl::NDRange(out_w, out_h));
}

void enqueue_clear_halo(Device& d, const DeviceTensor& t) {
  if (t.halo == 0) return;
  cl::Kernel& k = d.kernel("clear_halo");
  const int ring = 2 * t.halo * (t.w + 2 * t.halo) + 2 * t.halo * t.h;
  k.setArg(0, t.buffer);
  k.setArg(1, t.h);
  k.setArg(2, t.w);
  k.setArg(3, t.halo);
  k.setArg(4, t.layout == Layout::kBlocked16 ? 16 : 1);
  d.launch(k, cl::NDRange(ring, size_t(t.n) * t.total));
}

const OpDef kInputConvertOp = [] {
  OpDef op{OpKind::kInputConvert, "input"};
  op.enqueue = [](const DeviceOpArgs& a) {
    enqueue_input_convert(a.device, a.rgb, a.valid_w, a.valid_h, a.graph.arch, a.output,
                          a.scratch.input);
  };
  // Each image's gain and offset, for architectures that standardize (a few bytes, so always).
  op.scratch = [](const Device&, const PackedConv*, const DeviceTensor& out) {
    return ConvScratchSize{size_t(2) * out.n, 0};
  };
  op.reference = [](const ReferenceOpArgs& a) {
    ref::input_convert(a.rgb, a.valid_w, a.valid_h, a.graph.arch, a.output);
  };
  return op;
}();

}  // namespace camdepth
