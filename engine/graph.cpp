#include "engine/graph.h"

#include <algorithm>
#include <numeric>
#include <optional>

#include "engine/error.h"
#include "engine/ops/op.h"

namespace camdepth {

int head_channels(bool normals) { return normals ? 5 : 2; }

int Padding::max() const { return std::max(std::max(top, left), std::max(bottom, right)); }

namespace {

constexpr int kCamMapChannels = 6;

class Builder {
 public:
  Builder(const Architecture& arch, int n, int h, int w) {
    g_.arch = arch;
    g_.n = n;
    g_.h = h;
    g_.w = w;
  }

  int tensor(const std::string& name, std::vector<int> segment_channels, int h, int w,
             Layout layout = Layout::kBlocked16) {
    TensorDef t;
    t.name = name;
    t.n = g_.n;
    t.h = h;
    t.w = w;
    t.layout = layout;
    for (int c : segment_channels) {
      t.segments.push_back({c, t.c});
      t.c += c;
    }
    g_.tensors.push_back(t);
    return static_cast<int>(g_.tensors.size()) - 1;
  }
  const TensorDef& def(int t) const { return g_.tensors[t]; }

  // Symmetric "same" padding unless `pad` says otherwise (TensorFlow's SAME at stride 2 pads
  // only the bottom and right); the kernels take one top/left offset, so top == left.
  int conv(const std::string& name, const std::string& bn, int input, View out, int cout, int k,
           int stride, Activation act, int residual = -1, std::optional<Padding> pad = {}) {
    Node nd;
    nd.kind = OpKind::kConv;
    nd.name = name;
    nd.bn_name = bn;
    nd.input = {input, -1};
    nd.residual = {residual, -1};
    nd.output = out;
    nd.cin = def(input).c;
    nd.cout = cout;
    nd.kernel = k;
    nd.stride = stride;
    nd.padding = pad.value_or(Padding::uniform(k / 2));
    if (nd.padding.top != nd.padding.left)
      fail(ErrorKind::kInvalidModel, name + ": a convolution pads its top and left alike");
    nd.pad = nd.padding.max();
    nd.activation = act;
    nd.slope = g_.arch.decoder.leaky_slope;
    return add(nd);
  }
  // Convenience: a conv into a fresh single-segment tensor.
  int conv_new(const std::string& name, const std::string& bn, int input, int cout, int k,
               int stride, Activation act, int residual = -1, std::optional<Padding> pad = {}) {
    const TensorDef& in = def(input);
    const Padding p = pad.value_or(Padding::uniform(k / 2));
    const int oh = (in.h + p.top + p.bottom - k) / stride + 1;
    const int ow = (in.w + p.left + p.right - k) / stride + 1;
    const int t = tensor(name, {cout}, oh, ow);
    conv(name, bn, input, {t, 0}, cout, k, stride, act, residual, p);
    return t;
  }
  int depthwise_new(const std::string& name, int input, int k, int stride, Padding pad,
                    Activation act) {
    const TensorDef& in = def(input);
    Node nd;
    nd.kind = OpKind::kDepthwise;
    nd.name = name;
    nd.input = {input, -1};
    nd.cin = nd.cout = in.c;
    nd.kernel = k;
    nd.stride = stride;
    nd.padding = pad;
    nd.pad = pad.max();
    nd.activation = act;
    const int oh = (in.h + pad.top + pad.bottom - k) / stride + 1;
    const int ow = (in.w + pad.left + pad.right - k) / stride + 1;
    nd.output = {tensor(name, {in.c}, oh, ow), 0};
    add(nd);
    return nd.output.tensor;
  }
  int upsample_new(const std::string& name, int input, int residual) {
    const TensorDef& in = def(input);
    Node nd;
    nd.kind = OpKind::kUpsample;
    nd.name = name;
    nd.input = {input, -1};
    nd.residual = {residual, -1};
    nd.cin = nd.cout = in.c;
    nd.output = {tensor(name, {in.c}, in.h * 2, in.w * 2), 0};
    add(nd);
    return nd.output.tensor;
  }
  void deconv(const std::string& name, int input, View out, int cout, Activation act) {
    Node nd;
    nd.kind = OpKind::kDeconv;
    nd.name = name;
    nd.input = {input, -1};
    nd.output = out;
    nd.cin = def(input).c;
    nd.cout = cout;
    nd.kernel = 4;
    nd.stride = 2;
    nd.pad = 1;
    nd.activation = act;
    nd.slope = g_.arch.decoder.leaky_slope;
    add(nd);
  }
  void simple(OpKind kind, int input, View out, const std::string& name = "") {
    Node nd;
    nd.kind = kind;
    nd.name = name;
    nd.input = {input, -1};
    nd.output = out;
    add(nd);
  }
  int add(const Node& nd) {
    g_.nodes.push_back(nd);
    return static_cast<int>(g_.nodes.size()) - 1;
  }
  Graph& graph() { return g_; }

 private:
  Graph g_;
};

// torchvision ResNet block naming, so that pretrained encoders load unchanged.
int basic_block(Builder& b, const std::string& p, int x, int width, int stride) {
  const int cin = b.def(x).c;
  int shortcut = x;
  if (stride != 1 || cin != width)
    shortcut = b.conv_new(p + ".downsample.0", p + ".downsample.1", x, width, 1, stride,
                          Activation::kNone);
  const int y = b.conv_new(p + ".conv1", p + ".bn1", x, width, 3, stride, Activation::kRelu);
  return b.conv_new(p + ".conv2", p + ".bn2", y, width, 3, 1, Activation::kRelu, shortcut);
}

int bottleneck_block(Builder& b, const std::string& p, int x, int width, int expansion,
                     int stride) {
  const int cin = b.def(x).c;
  const int cout = width * expansion;
  int shortcut = x;
  if (stride != 1 || cin != cout)
    shortcut =
        b.conv_new(p + ".downsample.0", p + ".downsample.1", x, cout, 1, stride, Activation::kNone);
  const int y1 = b.conv_new(p + ".conv1", p + ".bn1", x, width, 1, 1, Activation::kRelu);
  const int y2 = b.conv_new(p + ".conv2", p + ".bn2", y1, width, 3, stride, Activation::kRelu);
  return b.conv_new(p + ".conv3", p + ".bn3", y2, cout, 1, 1, Activation::kRelu, shortcut);
}

// MobileNetV1 / FastDepth: `encoder.0.conv`, then `encoder.N.dw` + `encoder.N.pw`; symmetric
// padding 1 on every 3x3, as FastDepth's PyTorch original (padding=1).
std::vector<int> build_mobilenet_v1(Builder& b, const EncoderSpec& e, int image) {
  int x = b.conv_new("encoder.0.conv", "", image, e.stem.channels, 3, 2, e.activation);
  std::vector<int> skips{x};
  for (size_t i = 0; i < e.blocks.size(); ++i) {
    const std::string p = "encoder." + std::to_string(i + 1);
    const DepthwiseBlockSpec& blk = e.blocks[i];
    x = b.depthwise_new(p + ".dw", x, 3, blk.stride, Padding::uniform(1), e.activation);
    x = b.conv_new(p + ".pw", "", x, blk.width, 1, 1, e.activation);
    if (blk.stride == 2) skips.push_back(x);
    skips.back() = x;
  }
  return skips;
}

// TensorFlow's SAME padding of a 3x3 on the even sizes the graph has: symmetric at stride 1;
// at stride 2 nothing on the top and left and one on the bottom and right.
Padding tf_same_3x3(int stride) { return stride == 1 ? Padding::uniform(1) : Padding{0, 0, 1, 1}; }

// MobileNetV2 (the ImageNet file's names under `encoder.`): inverted residual blocks, the
// block's input added to its linear projection when stride and width allow.
std::vector<int> build_mobilenet_v2(Builder& b, const EncoderSpec& e, int image) {
  const Activation act = e.activation;
  int x = b.conv_new("encoder.features.0.conv", "", image, e.stem.channels, 3, 2, act, -1,
                     tf_same_3x3(2));
  std::vector<int> skips{x};
  for (size_t i = 0; i < e.blocks.size(); ++i) {
    const std::string p = "encoder.features." + std::to_string(i + 1);
    const DepthwiseBlockSpec& blk = e.blocks[i];
    const int cin = b.def(x).c;
    int y = x;
    if (blk.expansion != 1) y = b.conv_new(p + ".expand", "", y, cin * blk.expansion, 1, 1, act);
    y = b.depthwise_new(p + ".dw", y, 3, blk.stride, tf_same_3x3(blk.stride), act);
    const bool residual = blk.stride == 1 && cin == blk.width;
    x = b.conv_new(p + ".project", "", y, blk.width, 1, 1, Activation::kNone, residual ? x : -1);
    if (blk.stride == 2) skips.push_back(x);
    skips.back() = x;
  }
  if (e.head_channels > 0) {
    const std::string name = "encoder.features." + std::to_string(e.blocks.size() + 1) + ".conv";
    skips.back() = x = b.conv_new(name, "", x, e.head_channels, 1, 1, act);
  }
  return skips;
}

// Returns the skip feature of every level, finest first.
std::vector<int> build_encoder(Builder& b, const EncoderSpec& e, int image) {
  if (e.type == EncoderType::kMobileNetV1) return build_mobilenet_v1(b, e, image);
  if (e.type == EncoderType::kMobileNetV2) return build_mobilenet_v2(b, e, image);
  std::vector<int> skips;
  int x = b.conv_new("encoder.conv1", "encoder.bn1", image, e.stem.channels, e.stem.kernel, 2,
                     Activation::kRelu);
  skips.push_back(x);
  if (e.stem.max_pool) {
    const TensorDef in = b.def(x);
    const int t = b.tensor("encoder.maxpool", {in.c}, (in.h - 1) / 2 + 1, (in.w - 1) / 2 + 1);
    b.simple(OpKind::kMaxPool, x, {t, 0});
    x = t;
    skips.push_back(-1);  // filled by the first stage
  }
  for (size_t s = 0; s < e.stages.size(); ++s) {
    const StageSpec& st = e.stages[s];
    for (int i = 0; i < st.depth; ++i) {
      const std::string p = "encoder.layer" + std::to_string(s + 1) + "." + std::to_string(i);
      const int stride = i == 0 ? st.stride : 1;
      x = e.block == BlockType::kBasic ? basic_block(b, p, x, st.width, stride)
                                       : bottleneck_block(b, p, x, st.width, e.expansion, stride);
    }
    if (st.stride == 2) skips.push_back(x);
    skips.back() = x;
  }
  return skips;
}

// The CAM-Conv (or, without CAM-Convs, the plain conv) on the skip connection of a level.
// The maps become a first segment of the skip tensor itself, so the encoder writes its
// features straight into the concatenation and its later layers read only their segment.
void skip_conv(Builder& b, int level, int skip, View out) {
  const Architecture& a = b.graph().arch;
  if (a.camconv) {
    Graph& g = b.graph();
    TensorDef& s = g.tensors[skip];
    const int features = s.c;
    s.segments = {{kCamMapChannels, 0}, {features, kCamMapChannels}};
    s.c = features + kCamMapChannels;
    for (Node& nd : g.nodes) {
      for (View* v : {&nd.input, &nd.residual, &nd.output})
        if (v->tensor == skip) v->segment = 1;
    }
    b.simple(OpKind::kCamMaps, -1, {skip, 0},
             "decoder.level" + std::to_string(level) + ".camconv_maps");
  }
  b.conv("decoder.skip" + std::to_string(level), "", skip, out, a.decoder.skip_widths[level - 1],
         a.decoder.skip_kernel, 1, a.decoder.activation);
}

// FastDepth's NNConv5 decoder: per level a depthwise k x k and a 1x1 convolution, nearest x2
// and the additive skip; then a 1x1 convolution to metric depth and the depth heads.
void build_fastdepth_decoder(Builder& b, const std::vector<int>& skips) {
  const Architecture& a = b.graph().arch;
  const FastDepthDecoderSpec& d = a.fastdepth;
  const int levels = static_cast<int>(d.widths.size());
  const int pad = d.kernel / 2;
  int x = skips.back();
  for (int i = 1; i <= levels; ++i) {
    const std::string p = "decoder." + std::to_string(i);
    x = b.depthwise_new(p + ".dw", x, d.kernel, 1, Padding::uniform(pad), d.activation);
    x = b.conv_new(p + ".pw", "", x, d.widths[i - 1], 1, 1, d.activation);
    const int level = levels - i;
    const bool add = std::find(d.additive_skip_levels.begin(), d.additive_skip_levels.end(),
                               level) != d.additive_skip_levels.end();
    x = b.upsample_new(p + ".up", x, add ? skips[level - 1] : -1);
  }
  const std::string p = "decoder." + std::to_string(levels + 1);
  x = b.conv_new(p + ".pw", "", x, 1, 1, 1, d.activation);
  const TensorDef depth = b.def(x);
  const int out = b.tensor("prediction", {head_channels(true)}, depth.h, depth.w, Layout::kPlain);
  Node nd;
  nd.kind = OpKind::kDepthHeads;
  nd.name = "depth_heads";
  nd.input = {x, -1};
  nd.output = {out, 0};
  nd.normals = true;
  b.add(nd);
  b.graph().depth_output = out;
  b.graph().normals_output = out;
}

}  // namespace

Graph build_graph(const Architecture& arch, int n, int h, int w) {
  const int m = arch.size_multiple;
  if (n <= 0 || h <= 0 || w <= 0 || h % m != 0 || w % m != 0)
    fail(ErrorKind::kInvalidArgument, "network input " + std::to_string(w) + "x" +
                                          std::to_string(h) + " is not a positive multiple of " +
                                          std::to_string(m));
  Builder b(arch, n, h, w);
  const int image = b.tensor("image", {3}, h, w, Layout::kPlain);
  b.graph().image = image;
  b.simple(OpKind::kInputConvert, -1, {image, 0});
  const std::vector<int> skips = build_encoder(b, arch.encoder, image);
  if (arch.network == Network::kFastDepth) {
    build_fastdepth_decoder(b, skips);
    return b.graph();
  }
  const int levels = arch.levels();
  const DecoderSpec& d = arch.decoder;

  // Bottleneck: its CAM-Conv output is the first decoder feature.
  const TensorDef deepest = b.def(skips[levels - 1]);
  int feature = b.tensor("decoder.feature" + std::to_string(levels), {d.skip_widths[levels - 1]},
                         deepest.h, deepest.w);
  skip_conv(b, levels, skips[levels - 1], {feature, 0});
  int finest_normals = levels;
  for (int l = levels; l >= 1; --l)
    if (arch.predictions[l - 1].normals) finest_normals = l;
  int pred = -1;
  for (int level = levels; level >= 1; --level) {
    const std::string p = "decoder.level" + std::to_string(level);
    if (level < levels) {
      const TensorDef s = b.def(skips[level - 1]);
      const int kp = head_channels(arch.predictions[level].normals);
      const int cat =
          b.tensor(p + ".concat", {d.widths[level - 1], d.skip_widths[level - 1], kp}, s.h, s.w);
      b.deconv(p + ".upconv", feature, {cat, 0}, d.widths[level - 1], d.activation);
      skip_conv(b, level, skips[level - 1], {cat, 1});
      if (d.upsample_prediction_upconv) {
        b.deconv(p + ".pred_upconv", pred, {cat, 2}, kp, Activation::kNone);
      } else {
        b.simple(OpKind::kResize, pred, {cat, 2});
      }
      feature = cat;
      for (int i = 0; i < d.convs_per_level; ++i)
        feature = b.conv_new(p + ".conv" + std::to_string(i + 1), "", feature, d.widths[level - 1],
                             3, 1, d.activation);
    }
    const bool normals = arch.predictions[level - 1].normals;
    pred = b.conv_new(p + ".head", "", feature, head_channels(normals), 3, 1, Activation::kNone);
    const TensorDef pd = b.def(pred);
    if (level == 1 || level == finest_normals) {
      const int out =
          b.tensor(p + ".prediction", {head_channels(normals)}, pd.h, pd.w, Layout::kPlain);
      Node nd;
      nd.kind = OpKind::kHeads;
      nd.name = p + ".heads";
      nd.input = {pred, -1};
      nd.output = {out, 0};
      nd.normals = normals;
      b.add(nd);
      if (level == 1) b.graph().depth_output = out;
      if (normals) b.graph().normals_output = out;
    }
  }
  return b.graph();
}

std::vector<std::vector<int>> Graph::consumers() const {
  std::vector<std::vector<int>> c(tensors.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].input.tensor >= 0) c[nodes[i].input.tensor].push_back(static_cast<int>(i));
    if (nodes[i].residual.tensor >= 0) c[nodes[i].residual.tensor].push_back(static_cast<int>(i));
  }
  return c;
}

double Graph::node_flops(const Node& nd) const {
  const OpDef& op = op_def(nd.kind);
  return op.flops ? op.flops(*this, nd) : 0;
}

double Graph::flops() const {
  double total = 0;
  for (const Node& nd : nodes) total += node_flops(nd);
  return total;
}

std::vector<ParamSpec> parameter_specs(const Architecture& arch) {
  const int m = arch.size_multiple;
  const Graph g = build_graph(arch, 1, m, m);
  std::vector<ParamSpec> specs;
  for (const Node& nd : g.nodes) {
    const OpDef& op = op_def(nd.kind);
    if (!op.has_weights()) continue;
    specs.push_back({nd.name + ".weight", op.weight_shape(nd)});
    if (nd.bn_name.empty()) {
      specs.push_back({nd.name + ".bias", {nd.cout}});
    } else {
      for (const char* s : {".weight", ".bias", ".running_mean", ".running_var"})
        specs.push_back({nd.bn_name + s, {nd.cout}});
    }
  }
  return specs;
}

}  // namespace camdepth
