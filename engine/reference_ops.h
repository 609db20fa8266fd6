#pragma once
// Plain C++ definitions of every op, written for clarity rather than speed. They are the
// ground truth the OpenCL kernels are tested against, and their semantics follow PyTorch
// (conv2d, conv_transpose2d, max_pool2d, interpolate) so that trained weights mean the same.
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/architecture.h"
#include "engine/camera.h"
#include "engine/graph.h"

namespace camdepth::ref {

struct Tensor {  // NCHW float
  int n = 0, c = 0, h = 0, w = 0;
  std::vector<float> data;
  Tensor() = default;
  Tensor(int n_, int c_, int h_, int w_)
      : n(n_), c(c_), h(h_), w(w_), data(size_t(n_) * c_ * h_ * w_) {}
  float& at(int in, int ic, int y, int x) { return data[((size_t(in) * c + ic) * h + y) * w + x]; }
  float at(int in, int ic, int y, int x) const {
    return data[((size_t(in) * c + ic) * h + y) * w + x];
  }
};

// A channel range of a tensor: what a producer writes, or a consumer reads, of a concat.
struct ConstSlice {
  const Tensor* t;
  int offset;
  int channels;
  float at(int n, int c, int y, int x) const { return t->at(n, offset + c, y, x); }
};
struct Slice {
  Tensor* t;
  int offset;
  int channels;
  operator ConstSlice() const { return {t, offset, channels}; }
};
inline ConstSlice whole(const Tensor& t) { return {&t, 0, t.c}; }
inline Slice whole(Tensor& t) { return {&t, 0, t.c}; }

float activate(float v, Activation a, float slope);

// weight [cout][cin][k][k]; pad zeros on the top and left, and on the bottom and right as many
// as the output's size needs (the graph's "same" padding, or TensorFlow's SAME at stride 2).
void conv2d(ConstSlice in, const float* weight, const float* bias, int cout, int kernel, int stride,
            int pad, Activation act, float slope, const ConstSlice* residual, Slice out);
// weight [cin][cout][4][4]; stride 2, padding 1: out = 2 * in.
void deconv4x4s2(ConstSlice in, const float* weight, const float* bias, int cout, Activation act,
                 float slope, Slice out);
void maxpool3x3s2(ConstSlice in, Slice out);
// weight [c][1][k][k] (PyTorch groups = channels); padding per side.
void depthwise_conv2d(ConstSlice in, const float* weight, const float* bias, int kernel, int stride,
                      Padding pad, Activation act, float slope, Slice out);
// PyTorch "nearest": out(y, x) = in(floor(y * in_h / out_h), floor(x * in_w / out_w)), plus
// the residual at (y, x) when given.
void upsample_nearest(ConstSlice in, const ConstSlice* residual, Slice out);

// Depth heads, for networks that predict metric depth d (for focal f_n when focal-normalized;
// d * f / f_n for a camera of focal f) and neither confidence nor normals:
// - inverse depth 1 / d (0 where d <= kMinDepthHeadsInput: no depth);
// - normals of the surface the depth map describes: the cross product of the central
//   differences of the back-projected points (one-sided at the border), facing the camera;
// - confidence exp(-s |grad ln d|) with s = kDepthHeadsEdgeSharpness: depth discontinuities,
//   where such networks err most, get little; a geometric estimate, not a learned one.
constexpr float kMinDepthHeadsInput = 1e-3f;
constexpr float kDepthHeadsEdgeSharpness = 10.f;
void depth_heads(ConstSlice depth, std::optional<float> focal_normalization,
                 const std::vector<Intrinsics>& k, Slice out);
void resize_bilinear(ConstSlice in, bool align_corners, Slice out);
// Six maps [nc_x, nc_y, fov_x, fov_y, cc_x, cc_y] at the size of out, for a network input of
// full_w x full_h and one intrinsics per sample.
void camconv_maps(const std::vector<Intrinsics>& k, int full_w, int full_h, Slice out);
// raw [inverse depth, confidence, (normals x3)] -> activated; inverse depth de-normalized
// with f_n / mean focal of each sample when focal normalization is on.
void heads(ConstSlice raw, bool normals, std::optional<float> focal_normalization, bool softplus,
           const std::vector<Intrinsics>& k, Slice out);
// 8-bit RGB, n images of valid_w x valid_h packed one after another, to the normalized input:
// RGB or luma (arch.input_colour), each image standardized over its valid region where
// arch.input_standardization says so, then input_mean / input_std; the padding is zero.
void input_convert(const uint8_t* rgb, int valid_w, int valid_h, const Architecture& arch,
                   Slice out);
// Samples channels [c0, c0 + channels) of sample n of a prediction onto an output grid of
// out_w x out_h whose pixel u maps to prediction coordinate (u + 0.5) * scale - 0.5; with
// normalize, each sampled 3-vector is rescaled to unit length. dst: planar [channels][h][w],
// or with interleaved [h][w][channels].
void sample_output(ConstSlice pred, int n, int c0, int channels, float scale_x, float scale_y,
                   bool normalize, bool interleaved, int out_w, int out_h, float* dst);

}  // namespace camdepth::ref
