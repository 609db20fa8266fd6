#include "engine/error.h"
#include "engine/ops/op.h"
#include "engine/ops/ops.h"

namespace camdepth {

PackedConv pack_deconv(Device& d, const ConvWeights& w, int cin, int cout,
                       const std::vector<int>& input_channels) {
  PackedConv c;
  c.transposed = true;
  c.cin = cin;
  c.cout = cout;
  c.kernel = 4;
  c.stride = 2;
  c.pad = 1;
  const int blocks = (cout + 15) / 16;
  c.out_per_item = blocks % 2 == 0 ? 2 : 1;
  c.groups = blocks / c.out_per_item;
  const int cob = c.out_per_item;
  count_edge_lanes(c, input_channels);
  const int phys = static_cast<int>(input_channels.size());
  // [group][cin/16][4 ky][16 ci][4 kx][cob*16 co] from PyTorch's [cin][cout][4][4].
  std::vector<float> packed(size_t(c.groups) * phys * 16 * cob * 16, 0.f);
  for (int g = 0; g < c.groups; ++g)
    for (int p = 0; p < phys; ++p) {
      const int ci = input_channels[p];
      if (ci < 0) continue;
      for (int ky = 0; ky < 4; ++ky)
        for (int kx = 0; kx < 4; ++kx)
          for (int j = 0; j < cob * 16; ++j) {
            const int co = g * cob * 16 + j;
            if (co >= cout) continue;
            const size_t dst =
                ((((size_t(g) * (phys / 16) + p / 16) * 4 + ky) * 16 + p % 16) * 4 + kx) * cob *
                    16 +
                j;
            packed[dst] = w.weight[((size_t(ci) * cout + co) * 4 + ky) * 4 + kx];
          }
    }
  c.weights = upload_constant(d, packed);
  c.bias = upload_constant(d, padded_bias(w, cout));
  return c;
}

void enqueue_deconv(Device& d, const PackedConv& c, const DeviceTensor& in, const DeviceTensor& out,
                    Activation act, float slope) {
  if (in.halo < 1) fail(ErrorKind::kDevice, "up-convolution input needs a one-pixel halo");
  // Part-used input blocks (a prediction's 2 or 5 channels) stop the channel loop at their
  // last lane, as in the convolutions: the 2-channel up-convolution at the finest level of the
  // FastDepth U-Net at 320x256 took 0.14 ms multiplying empty lanes, 0.06 without. Wider
  // up-convolutions read whole blocks and have no such variant.
  const bool edges = c.out_per_item == 1 && c.part_used_edges();
  cl::Kernel& k = d.kernel(c.out_per_item == 2 ? "deconv4x4s2_co32"
                           : edges             ? "deconv4x4s2_co16_edges"
                                               : "deconv4x4s2_co16");
  int a = 0;
  k.setArg(a++, in.buffer);
  k.setArg(a++, in.total);
  k.setArg(a++, in.h);
  k.setArg(a++, in.w);
  k.setArg(a++, in.halo);
  k.setArg(a++, in.offset);
  k.setArg(a++, in.span);
  k.setArg(a++, c.weights);
  k.setArg(a++, c.bias);
  k.setArg(a++, out.buffer);
  k.setArg(a++, out.total);
  k.setArg(a++, out.halo);
  k.setArg(a++, out.offset);
  k.setArg(a++, static_cast<int>(act));
  k.setArg(a++, slope);
  k.setArg(a++, c.groups);
  k.setArg(a++, c.first_lanes);
  k.setArg(a++, c.last_lanes);
  constexpr int kPositions = 4;  // DPIX in deconv.cl
  d.launch(k, cl::NDRange((in.w + kPositions - 1) / kPositions, out.h, size_t(out.n) * c.groups));
}

const OpDef kDeconvOp = [] {
  OpDef op{OpKind::kDeconv, "upconv"};
  op.weight_shape = [](const Node& nd) { return std::vector<int>{nd.cin, nd.cout, 4, 4}; };
  op.flops = [](const Graph& g, const Node& nd) {
    const TensorDef& in = g.tensors[nd.input.tensor];
    return 2.0 * g.n * in.h * in.w * nd.cout * nd.cin * 16;
  };
  op.pack = [](Device& d, const Graph&, const Node& nd, const ConvWeights& w,
               const std::vector<int>& input_channels) {
    return pack_deconv(d, w, nd.cin, nd.cout, input_channels);
  };
  op.enqueue = [](const DeviceOpArgs& a) {
    enqueue_deconv(a.device, *a.weights, a.input, a.output, a.node.activation, a.node.slope);
  };
  op.reference = [](const ReferenceOpArgs& a) {
    ref::deconv4x4s2(a.input, a.weights->weight.data(), a.weights->bias.data(), a.node.cout,
                     a.node.activation, a.node.slope, a.output);
  };
  return op;
}();

}  // namespace camdepth
