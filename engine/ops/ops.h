#pragma once
// Host side of every OpenCL kernel family: weight packing and enqueueing. One .cpp per
// family, beside its kernels/<family>.cl. Nothing here waits: callers enqueue a whole network
// on the device's in-order queue and wait once.
#include <vector>

#include "engine/architecture.h"
#include "engine/device.h"
#include "engine/graph.h"
#include "engine/model.h"

namespace camdepth {

// A view of an activation buffer. Blocked: `total` channel blocks of 16, the view starts at
// block `offset` and spans `span` blocks. Plain: counts are channels.
struct DeviceTensor {
  cl::Buffer buffer;
  Layout layout = Layout::kBlocked16;
  int n = 1, h = 0, w = 0, halo = 0;
  int total = 0, offset = 0, span = 0;

  size_t floats() const;  // buffer size this tensor needs, slack for tile over-reads included
  // Float index of channel c (of the view) at pixel (y, x) of sample n in the buffer.
  size_t index(int n, int c, int y, int x) const;
};

// Channels [0, channels) of the view, read back (blocking) as dense NCHW.
std::vector<float> download(Device& d, const DeviceTensor& t, int channels);

struct PackedConv {
  cl::Buffer weights, bias;
  bool transposed = false, plain_input = false;
  int cin = 0, cout = 0, kernel = 1, stride = 1, pad = 0;
  int out_per_item = 2;  // channel blocks per work-item (1, 2 or 3)
  int groups = 0;        // work-item groups along output channels
  // 2 or 5 outputs (the prediction heads): the few-outputs kernel, weights packed
  // [cin/16][tap][cout][16 ci]; 0: the tiled kernels.
  int few_outputs = 0;
  // Winograd F(2x2, 3x3) (kernels/winograd.cl): weights packed per transformed position;
  // needs a ConvScratch. cin_blocks: the input view's span it was packed for.
  bool winograd = false;
  int cin_blocks = 0;
  // Used lanes of the input's first and last channel blocks (16: all); see kernels/common.cl.
  int first_lanes = 16, last_lanes = 16;
  // Depthwise (kernels/depthwise.cl): weights [block][tap][16]; explicit top/left padding
  // (pad: the largest of the four sides, the halo it needs).
  bool depthwise = false;
  int pad_top = 0, pad_left = 0;
  bool part_used_edges() const { return first_lanes < 16 || last_lanes < 16; }
};

enum class ConvAlgorithm {
  kAuto,      // Winograd for 3x3 stride-1 "same" convolutions wide enough (DeviceParams)
  kDirect,    // the direct kernels only
  kWinograd,  // Winograd, or an error if the convolution does not allow it
};

// Device memory a Winograd convolution needs for its transformed tensors, in floats.
struct ConvScratchSize {
  size_t input_floats = 0, product_floats = 0;
};
struct ConvScratch {
  cl::Buffer input, products;
  ConvScratchSize size;
};
// Zero for direct convolutions. out: the convolution's output view.
ConvScratchSize conv_scratch_size(const Device& d, const PackedConv& c, const DeviceTensor& out);
ConvScratch make_conv_scratch(Device& d, ConvScratchSize size);

// input_channels[i]: the logical input channel stored at physical channel i of the input view
// (blocked: span * 16 entries), or -1 for a zero-padding lane.
// pad < 0: kernel / 2 ("same" padding for odd kernels).
PackedConv pack_conv(Device& d, const ConvWeights& w, int cin, int cout, int kernel, int stride,
                     bool plain_input, const std::vector<int>& input_channels, int pad = -1,
                     ConvAlgorithm algorithm = ConvAlgorithm::kAuto);
PackedConv pack_deconv(Device& d, const ConvWeights& w, int cin, int cout,
                       const std::vector<int>& input_channels);

// scratch: needed by Winograd convolutions, at least conv_scratch_size() big.
void enqueue_conv(Device& d, const PackedConv& c, const DeviceTensor& in, const DeviceTensor& out,
                  const DeviceTensor* residual, Activation act, float slope,
                  const ConvScratch* scratch = nullptr);
// Shared by the families' packing: a read-only device copy, and the bias padded with zeros to
// whole channel blocks.
cl::Buffer upload_constant(Device& d, const std::vector<float>& v);
// Sets c.first_lanes and c.last_lanes from a blocked input's channel map (plain: unchanged).
void count_edge_lanes(PackedConv& c, const std::vector<int>& input_channels);
std::vector<float> padded_bias(const ConvWeights& w, int cout);
// A tensor's (buffer, total, h, w, halo, offset) as six kernel arguments from `arg` on; returns
// the next argument's index.
int set_tensor_args(cl::Kernel& k, int arg, const DeviceTensor& t);
// Winograd's halves of the above (engine/ops/winograd.cpp).
PackedConv pack_winograd(Device& d, PackedConv c, const ConvWeights& w,
                         const std::vector<int>& input_channels);
void enqueue_winograd(Device& d, const PackedConv& c, const DeviceTensor& in,
                      const DeviceTensor& out, const DeviceTensor* residual, Activation act,
                      float slope, const ConvScratch& scratch);
void enqueue_deconv(Device& d, const PackedConv& c, const DeviceTensor& in, const DeviceTensor& out,
                    Activation act, float slope);
// input_channels: the input view's channel map; a depthwise convolution reads one segment.
PackedConv pack_depthwise(Device& d, const ConvWeights& w, int channels, int kernel, int stride,
                          Padding pad, const std::vector<int>& input_channels);
void enqueue_depthwise(Device& d, const PackedConv& c, const DeviceTensor& in,
                       const DeviceTensor& out, Activation act, float slope);
void enqueue_maxpool(Device& d, const DeviceTensor& in, const DeviceTensor& out);
void enqueue_upsample_nearest(Device& d, const DeviceTensor& in, const DeviceTensor& out,
                              const DeviceTensor* residual);
// depth: metric depth in lane 0 (blocked); intrinsics: float4 per sample of the network input.
void enqueue_depth_heads(Device& d, const DeviceTensor& depth, const cl::Buffer& intrinsics,
                         const cl::Buffer& depth_scale, const DeviceTensor& out);
void enqueue_resize(Device& d, const DeviceTensor& in, const DeviceTensor& out, bool align_corners);
// intrinsics: float4 (fx, fy, cx, cy) per sample of the network input full_w x full_h.
// scratch: at least camconv_scratch_bytes(out) bytes for the per-axis tables.
size_t camconv_scratch_bytes(const DeviceTensor& out);
void enqueue_camconv_maps(Device& d, const cl::Buffer& intrinsics, int full_w, int full_h,
                          const cl::Buffer& scratch, const DeviceTensor& out);
// depth_scale: one float per sample (f_n / f, or 1).
void enqueue_heads(Device& d, const DeviceTensor& raw, const cl::Buffer& depth_scale, bool softplus,
                   bool normals, const DeviceTensor& out);
// scratch: at least 2 floats per image (each one's gain and offset where arch standardizes).
void enqueue_input_convert(Device& d, const cl::Buffer& rgb, int valid_w, int valid_h,
                           const Architecture& arch, const DeviceTensor& out,
                           const cl::Buffer& scratch);
// Writes the floats of sample n to dst: planar [channels][out_h][out_w], or interleaved
// [out_h][out_w][channels].
void enqueue_sample_output(Device& d, const DeviceTensor& src, int n, int c0, int channels,
                           float scale_x, float scale_y, bool normalize, bool interleaved,
                           const cl::Buffer& dst, int out_w, int out_h);
void enqueue_clear_halo(Device& d, const DeviceTensor& whole_tensor);

}  // namespace camdepth
