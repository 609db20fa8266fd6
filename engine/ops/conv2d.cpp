#include "engine/error.h"
#include "engine/ops/op.h"
#include "engine/ops/ops.h"

namespace camdepth {

size_t DeviceTensor::floats() const {
  const size_t lanes = layout == Layout::kBlocked16 ? 16 : 1;
  const size_t pitch_w = size_t(w) + 2 * halo;
  const size_t body = size_t(n) * total * (size_t(h) + 2 * halo) * pitch_w * lanes;
  // Tiles of the convolution read up to a tile of pixels past a row's end; past the last row
  // those reads must stay inside the buffer (their results are never stored).
  const size_t slack = (2 * pitch_w + 64) * lanes;
  return body + slack;
}

size_t DeviceTensor::index(int in, int c, int y, int x) const {
  const size_t pw = size_t(w) + 2 * halo, ph = size_t(h) + 2 * halo;
  if (layout == Layout::kBlocked16) {
    const int cb = offset + c / 16;
    return (((size_t(in) * total + cb) * ph + y + halo) * pw + x + halo) * 16 + c % 16;
  }
  return ((size_t(in) * total + offset + c) * ph + y + halo) * pw + x + halo;
}

std::vector<float> download(Device& d, const DeviceTensor& t, int channels) {
  std::vector<float> host(t.floats());
  d.queue().enqueueReadBuffer(t.buffer, CL_TRUE, 0, host.size() * 4, host.data());
  std::vector<float> out(size_t(t.n) * channels * t.h * t.w);
  size_t i = 0;
  for (int n = 0; n < t.n; ++n)
    for (int c = 0; c < channels; ++c)
      for (int y = 0; y < t.h; ++y)
        for (int x = 0; x < t.w; ++x) out[i++] = host[t.index(n, c, y, x)];
  return out;
}

cl::Buffer upload_constant(Device& d, const std::vector<float>& v) {
  return cl::Buffer(d.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, v.size() * 4,
                    const_cast<float*>(v.data()));
}

int set_tensor_args(cl::Kernel& k, int arg, const DeviceTensor& t) {
  k.setArg(arg++, t.buffer);
  k.setArg(arg++, t.total);
  k.setArg(arg++, t.h);
  k.setArg(arg++, t.w);
  k.setArg(arg++, t.halo);
  k.setArg(arg++, t.offset);
  return arg;
}

std::vector<float> padded_bias(const ConvWeights& w, int cout) {
  std::vector<float> b(size_t((cout + 15) / 16) * 16, 0.f);
  for (int i = 0; i < cout; ++i) b[i] = w.bias[i];
  return b;
}

// A segment's channels fill its blocks from lane 0, so a block's used lanes end at its last
// mapped channel. Plain inputs have no blocks.
void count_edge_lanes(PackedConv& c, const std::vector<int>& input_channels) {
  if (c.plain_input || input_channels.empty()) return;
  auto used = [&](int block) {
    int lanes = 0;
    for (int l = 0; l < 16; ++l)
      if (input_channels[size_t(block) * 16 + l] >= 0) lanes = l + 1;
    return lanes;
  };
  c.first_lanes = used(0);
  c.last_lanes = used(static_cast<int>(input_channels.size()) / 16 - 1);
}

namespace {

void choose_tiling(PackedConv& c) {
  const int blocks = (c.cout + 15) / 16;
  // Plain-input (stem) convolutions have 16 and 32 channel variants only.
  c.out_per_item = blocks % 2 == 0 ? 2 : blocks % 3 == 0 && !c.plain_input ? 3 : 1;
  c.groups = blocks / c.out_per_item;
}

PackedConv pack_few_outputs(Device& d, PackedConv c, const ConvWeights& w,
                            const std::vector<int>& input_channels) {
  c.few_outputs = c.cout;
  c.groups = 1;
  const int kk = c.kernel * c.kernel, phys = static_cast<int>(input_channels.size());
  std::vector<float> packed(size_t(phys) * kk * c.cout, 0.f);
  for (int p = 0; p < phys; ++p) {
    const int ci = input_channels[p];
    if (ci < 0) continue;
    for (int t = 0; t < kk; ++t)
      for (int co = 0; co < c.cout; ++co)
        packed[((size_t(p / 16) * kk + t) * c.cout + co) * 16 + p % 16] =
            w.weight[(size_t(co) * c.cin + ci) * kk + t];
  }
  c.weights = upload_constant(d, packed);
  c.bias = upload_constant(d, padded_bias(w, c.cout));
  return c;
}

bool winograd_applies(const PackedConv& c) {
  return !c.plain_input && c.kernel == 3 && c.stride == 1 && c.pad == 1 && c.cout != 2 &&
         c.cout != 5;
}

bool winograd_pays(const Device& d, int physical_cin, int cout) {
  const DeviceParams& p = d.params();
  return p.winograd_min_channels > 0 && physical_cin >= p.winograd_min_channels &&
         cout >= p.winograd_min_outputs;
}

}  // namespace

PackedConv pack_conv(Device& d, const ConvWeights& w, int cin, int cout, int kernel, int stride,
                     bool plain_input, const std::vector<int>& input_channels, int pad,
                     ConvAlgorithm algorithm) {
  PackedConv c;
  c.plain_input = plain_input;
  c.cin = cin;
  c.cout = cout;
  c.kernel = kernel;
  c.stride = stride;
  c.pad = pad < 0 ? kernel / 2 : pad;
  choose_tiling(c);
  count_edge_lanes(c, input_channels);
  const int kk = kernel * kernel, cob = c.out_per_item;
  const int phys = static_cast<int>(input_channels.size());
  if (algorithm == ConvAlgorithm::kWinograd && !winograd_applies(c))
    fail(ErrorKind::kInvalidArgument, "Winograd needs a 3x3 stride-1 convolution with padding 1");
  if (winograd_applies(c) && (algorithm == ConvAlgorithm::kWinograd ||
                              (algorithm == ConvAlgorithm::kAuto && winograd_pays(d, phys, cout))))
    return pack_winograd(d, c, w, input_channels);
  if (!plain_input && (cout == 2 || cout == 5)) return pack_few_outputs(d, c, w, input_channels);
  std::vector<float> packed(size_t(c.groups) * phys * kk * cob * 16, 0.f);
  // Blocked: [group][cin/16][tap][16 ci][cob*16 co]; plain: [group][cin][tap][cob*16 co].
  for (int g = 0; g < c.groups; ++g)
    for (int p = 0; p < phys; ++p) {
      const int ci = input_channels[p];
      if (ci < 0) continue;
      for (int t = 0; t < kk; ++t)
        for (int j = 0; j < cob * 16; ++j) {
          const int co = g * cob * 16 + j;
          if (co >= cout) continue;
          const size_t dst =
              plain_input
                  ? ((size_t(g) * phys + p) * kk + t) * cob * 16 + j
                  : (((size_t(g) * (phys / 16) + p / 16) * kk + t) * 16 + p % 16) * cob * 16 + j;
          packed[dst] = w.weight[(size_t(co) * cin + ci) * kk + t];
        }
    }
  c.weights = upload_constant(d, packed);
  c.bias = upload_constant(d, padded_bias(w, cout));
  return c;
}

void enqueue_conv(Device& d, const PackedConv& c, const DeviceTensor& in, const DeviceTensor& out,
                  const DeviceTensor* residual, Activation act, float slope,
                  const ConvScratch* scratch) {
  if (in.halo < c.pad) fail(ErrorKind::kDevice, "conv input halo smaller than its padding");
  if (c.winograd) {
    if (!scratch) fail(ErrorKind::kDevice, "a Winograd convolution needs scratch buffers");
    enqueue_winograd(d, c, in, out, residual, act, slope, *scratch);
    return;
  }
  const char* family = c.plain_input   ? "conv2d_plain_co"
                       : c.stride == 1 ? "conv2d_blocked_s1_co"
                       : c.stride == 2 ? "conv2d_blocked_s2_co"
                                       : "conv2d_blocked_co";
  // A 1x1 convolution computes its part-used blocks whole (their zeros make that correct): its
  // lane checks cost more than the lanes they skip (the FastDepth U-Net's encoder, whose
  // point-wise inputs of 56, 88, 120... channels end in half blocks, ran 5-7% slower with them).
  const bool edges = c.stride == 1 && c.kernel > 1 && c.part_used_edges();
  const std::string name =
      c.few_outputs
          ? "conv2d_few_co" + std::to_string(c.few_outputs)
          : std::string(family) + std::to_string(16 * c.out_per_item) + (edges ? "_edges" : "");
  cl::Kernel& k = d.kernel(name);
  int a = 0;
  k.setArg(a++, in.buffer);
  k.setArg(a++, in.total);
  k.setArg(a++, in.h);
  k.setArg(a++, in.w);
  k.setArg(a++, in.halo);
  k.setArg(a++, in.offset);
  k.setArg(a++, c.plain_input ? c.cin : in.span);
  k.setArg(a++, c.weights);
  k.setArg(a++, c.bias);
  k.setArg(a++, out.buffer);
  k.setArg(a++, out.total);
  k.setArg(a++, out.h);
  k.setArg(a++, out.w);
  k.setArg(a++, out.halo);
  k.setArg(a++, out.offset);
  if (!c.plain_input) {
    const DeviceTensor& r = residual ? *residual : out;
    k.setArg(a++, r.buffer);
    k.setArg(a++, r.total);
    k.setArg(a++, r.halo);
    k.setArg(a++, r.offset);
    k.setArg(a++, residual ? 1 : 0);
  } else if (residual) {
    fail(ErrorKind::kDevice, "residual add on a plain-input convolution is not supported");
  }
  k.setArg(a++, c.kernel);
  k.setArg(a++, c.stride);
  k.setArg(a++, c.pad);
  k.setArg(a++, static_cast<int>(act));
  k.setArg(a++, slope);
  k.setArg(a++, c.groups);
  if (!c.plain_input) {
    k.setArg(a++, c.first_lanes);
    k.setArg(a++, c.last_lanes);
  }
  const int pix = c.few_outputs == 2 ? 8 : c.few_outputs == 5 ? 4 : d.params().conv_pixels;
  d.launch(k, cl::NDRange((out.w + pix - 1) / pix, out.h, size_t(out.n) * c.groups));
}

const OpDef kConvOp = [] {
  OpDef op{OpKind::kConv, "conv"};
  op.weight_shape = [](const Node& nd) {
    return std::vector<int>{nd.cout, nd.cin, nd.kernel, nd.kernel};
  };
  op.flops = [](const Graph& g, const Node& nd) {
    const TensorDef& out = g.tensors[nd.output.tensor];
    return 2.0 * g.n * out.h * out.w * nd.cout * nd.cin * nd.kernel * nd.kernel;
  };
  op.pack = [](Device& d, const Graph& g, const Node& nd, const ConvWeights& w,
               const std::vector<int>& input_channels) {
    const bool plain = g.tensors[nd.input.tensor].layout == Layout::kPlain;
    return pack_conv(d, w, nd.cin, nd.cout, nd.kernel, nd.stride, plain, input_channels,
                     nd.padding.top);
  };
  op.scratch = [](const Device& d, const PackedConv* c, const DeviceTensor& out) {
    return conv_scratch_size(d, *c, out);
  };
  op.enqueue = [](const DeviceOpArgs& a) {
    enqueue_conv(a.device, *a.weights, a.input, a.output, a.residual, a.node.activation,
                 a.node.slope, &a.scratch);
  };
  op.reference = [](const ReferenceOpArgs& a) {
    const Node& nd = a.node;
    ref::conv2d(a.input, a.weights->weight.data(), a.weights->bias.data(), nd.cout, nd.kernel,
                nd.stride, nd.padding.top, nd.activation, nd.slope, a.residual, a.output);
  };
  return op;
}();

}  // namespace camdepth
