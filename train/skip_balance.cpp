#include "train/skip_balance.h"

#include <string>

#include "engine/error.h"
#include "engine/graph.h"
#include "train/torch_net.h"

namespace camdepth::train {
namespace {

std::string block_name(size_t i) { return "encoder.features." + std::to_string(i + 1); }

void scale_tensor(Model& m, const std::string& name, double s) {
  for (float& v : m.tensors.at(name).values) v = float(v * s);
}

bool continues_stream(const DepthwiseBlockSpec& blk, int cin) {
  return blk.stride == 1 && cin == blk.width;
}

void require_mobilenet_v2(const Model& m) {
  if (m.arch.encoder.type != EncoderType::kMobileNetV2)
    fail(ErrorKind::kInvalidArgument, "skip balancing rescales MobileNetV2 residual streams; '" +
                                          m.arch.name + "' has another encoder");
}

// The block whose output each skip level reads, finest first, as build_mobilenet_v2 taps them
// (the last level reads the head when there is one: -1).
std::vector<int> skip_blocks(const EncoderSpec& e) {
  std::vector<int> out{-1};
  for (size_t i = 0; i < e.blocks.size(); ++i) {
    if (e.blocks[i].stride == 2) out.push_back(-1);
    out.back() = int(i);
  }
  if (e.head_channels > 0) out.back() = -1;
  return out;
}

}  // namespace

void rescale_streams(Model& m, const std::vector<double>& block_scale) {
  require_mobilenet_v2(m);
  const EncoderSpec& e = m.arch.encoder;
  if (block_scale.size() != e.blocks.size())
    fail(ErrorKind::kInvalidArgument, "rescale_streams: one scale per block");
  double in_scale = 1;  // the stem's output is ReLU6: never rescaled
  int cin = e.stem.channels;
  for (size_t i = 0; i < e.blocks.size(); ++i) {
    const DepthwiseBlockSpec& blk = e.blocks[i];
    const std::string p = block_name(i);
    if (continues_stream(blk, cin) && block_scale[i] != in_scale)
      fail(ErrorKind::kInvalidArgument, "rescale_streams: block " + std::to_string(i + 1) +
                                            " adds its input, so it keeps its scale");
    if (blk.expansion != 1)
      scale_tensor(m, p + ".expand.weight", 1 / in_scale);
    else if (in_scale != 1)
      fail(ErrorKind::kInvalidArgument,
           "rescale_streams: a block without expansion reads a "
           "rescaled stream through its ReLU6");
    scale_tensor(m, p + ".project.weight", block_scale[i]);
    scale_tensor(m, p + ".project.bias", block_scale[i]);
    in_scale = block_scale[i];
    cin = blk.width;
  }
  if (e.head_channels > 0)
    scale_tensor(m, "encoder.features." + std::to_string(e.blocks.size() + 1) + ".conv.weight",
                 1 / in_scale);
  else if (in_scale != 1)
    fail(ErrorKind::kInvalidArgument, "rescale_streams: the last stream is the deepest skip");
}

SkipBalance balance_skips(Model& m, const torch::Tensor& rgb, const std::vector<Intrinsics>& k,
                          double target) {
  require_mobilenet_v2(m);
  const EncoderSpec& e = m.arch.encoder;
  const Graph g = build_graph(m.arch, int(rgb.size(0)), int(rgb.size(1)), int(rgb.size(2)));
  std::vector<torch::Tensor> outs;
  {
    TorchNet net(m);
    net.train(false);
    torch::NoGradGuard no_grad;
    outs = net.forward(g, rgb, k);
  }
  auto stream_std = [&](int block) {
    const std::string name = block_name(size_t(block)) + ".project";
    for (const Node& nd : g.nodes)
      if (nd.name == name) {
        const TensorDef& t = g.tensors[size_t(nd.output.tensor)];
        const Segment& seg = t.segments[size_t(nd.output.segment < 0 ? 0 : nd.output.segment)];
        return outs[size_t(nd.output.tensor)]
            .narrow(1, seg.logical_offset, seg.channels)
            .std()
            .item<double>();
      }
    fail(ErrorKind::kInvalidModel, "skip balancing: the graph has no " + name);
  };
  SkipBalance r;
  std::vector<double> block_scale(e.blocks.size(), 1.0);
  for (int last : skip_blocks(e)) {
    double s = 1, sd = 0;
    if (last >= 0) {
      sd = stream_std(last);
      if (!(sd > 0)) fail(ErrorKind::kInvalidArgument, "skip balancing: a stream is all zero");
      s = target / sd;
      // Every block of the stream ending at `last` takes its scale.
      for (int i = last; i >= 0; --i) {
        block_scale[size_t(i)] = s;
        const int cin = i > 0 ? e.blocks[size_t(i) - 1].width : e.stem.channels;
        if (!continues_stream(e.blocks[size_t(i)], cin)) break;
      }
    }
    r.scale.push_back(s);
    r.std_before.push_back(sd);
  }
  rescale_streams(m, block_scale);
  return r;
}

}  // namespace camdepth::train
