#include "engine/error.h"
#include "engine/ops/op.h"
#include "engine/ops/ops.h"

namespace camdepth {

PackedConv pack_depthwise(Device& d, const ConvWeights& w, int channels, int kernel, int stride,
                          Padding pad, const std::vector<int>& input_channels) {
  if (input_channels.size() % 16 != 0)
    fail(ErrorKind::kInvalidArgument, "depthwise convolution needs a blocked input");
  PackedConv c;
  c.depthwise = true;
  c.cin = c.cout = channels;
  c.kernel = kernel;
  c.stride = stride;
  c.pad = pad.max();
  c.pad_top = pad.top;
  c.pad_left = pad.left;
  // Channel i of the output is channel i of the input: one filter per physical lane.
  const int taps = kernel * kernel;
  const size_t phys = input_channels.size();
  std::vector<float> packed(phys * taps, 0.f), bias(phys, 0.f);
  for (size_t p = 0; p < phys; ++p) {
    const int ch = input_channels[p];
    if (ch < 0) continue;
    if (ch != static_cast<int>(p))
      fail(ErrorKind::kInvalidArgument, "depthwise convolution reads one segment from lane 0");
    bias[p] = w.bias[ch];
    for (int t = 0; t < taps; ++t)
      packed[(p / 16 * taps + t) * 16 + p % 16] = w.weight[ch * taps + t];
  }
  c.weights = upload_constant(d, packed);
  c.bias = upload_constant(d, bias);
  return c;
}

void enqueue_depthwise(Device& d, const PackedConv& c, const DeviceTensor& in,
                       const DeviceTensor& out, Activation act, float slope) {
  if (in.halo < c.pad)
    fail(ErrorKind::kDevice, "depthwise input needs a halo of " + std::to_string(c.pad));
  const bool compiled_shape = (c.kernel == 3 || c.kernel == 5) && c.stride <= 2;
  cl::Kernel& k = d.kernel(compiled_shape ? "depthwise_conv_k" + std::to_string(c.kernel) + "s" +
                                                std::to_string(c.stride)
                                          : std::string("depthwise_conv"));
  int a = set_tensor_args(k, 0, in);
  k.setArg(a++, c.weights);
  k.setArg(a++, c.bias);
  a = set_tensor_args(k, a, out);
  k.setArg(a++, out.span);
  k.setArg(a++, c.kernel);
  k.setArg(a++, c.stride);
  k.setArg(a++, c.pad_top);
  k.setArg(a++, c.pad_left);
  k.setArg(a++, static_cast<int>(act));
  k.setArg(a++, slope);
  constexpr int kPixelsPerItem = 8;  // DW_PIX in kernels/depthwise.cl
  d.launch(k, cl::NDRange((out.w + kPixelsPerItem - 1) / kPixelsPerItem, out.h,
                          size_t(out.n) * out.span));
}

const OpDef kDepthwiseOp = [] {
  OpDef op{OpKind::kDepthwise, "depthwise"};
  op.weight_shape = [](const Node& nd) {
    return std::vector<int>{nd.cout, 1, nd.kernel, nd.kernel};
  };
  op.flops = [](const Graph& g, const Node& nd) {
    const TensorDef& out = g.tensors[nd.output.tensor];
    return 2.0 * g.n * out.h * out.w * nd.cout * nd.kernel * nd.kernel;
  };
  op.pack = [](Device& d, const Graph&, const Node& nd, const ConvWeights& w,
               const std::vector<int>& input_channels) {
    return pack_depthwise(d, w, nd.cin, nd.kernel, nd.stride, nd.padding, input_channels);
  };
  op.enqueue = [](const DeviceOpArgs& a) {
    enqueue_depthwise(a.device, *a.weights, a.input, a.output, a.node.activation, a.node.slope);
  };
  op.reference = [](const ReferenceOpArgs& a) {
    const Node& nd = a.node;
    ref::depthwise_conv2d(a.input, a.weights->weight.data(), a.weights->bias.data(), nd.kernel,
                          nd.stride, nd.padding, nd.activation, nd.slope, a.output);
  };
  return op;
}();

}  // namespace camdepth
