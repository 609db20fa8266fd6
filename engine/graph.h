#pragma once
// The network as a graph of ops over tensors, built from an Architecture for one input shape.
// The graph says what is computed; executors (the C++ reference and OpenCL) say how. Concats
// are not ops: a concatenated tensor has segments and each producer writes its own segment.
#include <string>
#include <vector>

#include "engine/architecture.h"

namespace camdepth {

enum class Layout { kPlain, kBlocked16 };  // NCHW, or NCHW16c with every segment 16-aligned

struct Segment {
  int channels = 0;
  int logical_offset = 0;  // channel index in the concatenated tensor
};

struct TensorDef {
  std::string name;
  int n = 1, c = 0, h = 0, w = 0;
  Layout layout = Layout::kBlocked16;
  std::vector<Segment> segments;
};

// A part of a tensor: one segment, or (segment = -1, inputs only) all of it.
struct View {
  int tensor = -1;
  int segment = -1;
};

// kDepthwise: one k x k filter per channel, explicit padding. kUpsample: nearest x2 (PyTorch
// "nearest"), plus the residual when there is one. kDepthHeads: a metric depth map (one
// channel) to the heads' plain [inverse depth, confidence, normals] (networks that predict
// depth only, such as FastDepth).
enum class OpKind {
  kInputConvert,
  kConv,
  kDeconv,
  kMaxPool,
  kResize,
  kCamMaps,
  kHeads,
  kDepthwise,
  kUpsample,
  kDepthHeads,
  kCount  // not an op: the number of kinds, for the registries' tests
};

struct Padding {
  int top = 0, left = 0, bottom = 0, right = 0;
  int max() const;
  bool symmetric() const { return top == bottom && left == right && top == left; }
  static Padding uniform(int p) { return {p, p, p, p}; }
};

struct Node {
  OpKind kind = OpKind::kConv;
  std::string name;     // parameter prefix of conv/deconv weights
  std::string bn_name;  // batch-norm folded into this conv; empty: the conv has a bias
  View input;           // tensor read; none for ops that make data from the request
  View residual;        // tensor added before the activation (conv, upsample)
  View output;          // always one segment
  int cin = 0, cout = 0, kernel = 1, stride = 1, pad = 0;
  Padding padding;  // conv, depthwise: per side (pad is their maximum, the halo they need)
  Activation activation = Activation::kNone;
  float slope = 0.f;
  bool align_corners = false;  // resize
  bool normals = false;        // heads: the level predicts normals
};

struct Graph {
  Architecture arch;
  int n = 1, h = 0, w = 0;  // network input: batch and padded size
  std::vector<TensorDef> tensors;
  std::vector<Node> nodes;
  int image = -1;  // plain NCHW, 3 channels
  int depth_output =
      -1;  // plain heads output of the finest level: [inverse depth, confidence, ...]
  int normals_output = -1;  // plain heads output of the finest level with normals; normals at 2..4

  // Which nodes read each tensor, in order; used for buffer lifetimes and halos.
  std::vector<std::vector<int>> consumers() const;
  double flops() const;
  double node_flops(const Node& nd) const;  // multiply-adds x 2
};

struct ParamSpec {
  std::string name;
  std::vector<int> shape;
};

// Builds the graph for batch n and padded input size h x w (multiples of size_multiple).
Graph build_graph(const Architecture& arch, int n, int h, int w);
// Every tensor a model file must hold for this architecture, in a stable order.
std::vector<ParamSpec> parameter_specs(const Architecture& arch);

int head_channels(bool normals);
// Ops whose parameters are `<name>.weight` and a bias (or a folded batch-norm).
bool has_weights(OpKind kind);

}  // namespace camdepth
