// The engine layer by layer: every node enqueued and waited for on its own.
#include <algorithm>
#include <iomanip>
#include <random>
#include <sstream>

#include "bench/network_profile.h"
#include "engine/executor.h"
#include "engine/ops/op.h"

namespace camdepth::bench {
namespace {

// The convolutions the FMA-peak target is about: 3x3, stride 1, 32 or more channels.
bool is_main_conv(const Node& nd) {
  return nd.kind == OpKind::kConv && nd.kernel == 3 && nd.stride == 1 && nd.cin >= 32 &&
         nd.cout >= 32;
}
// Everything but the encoder's and decoder's feature convolutions: up-convolutions, the
// prediction heads (their convolutions and activations), CAM-Conv maps, resizes, input.
bool is_other(const Node& nd) { return nd.kind != OpKind::kConv || nd.cout < 16; }

struct Sums {
  double total = 0, main = 0, main_flops = 0, other = 0;
};

}  // namespace

std::string per_layer_table(Device& d, int repeats, const Config& c, const Peak& peak) {
  NetworkRun r = describe(c);
  const PackedWeights weights = pack_weights(d, r.graph, r.model->folded());
  Executor ex(d, r.graph, weights);
  const cl::Buffer rgb(d.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, r.rgb.size(),
                       r.rgb.data());
  ex.set_inputs(rgb, c.w, c.h, r.k);
  std::ostringstream o;
  o << "| # | layer | op | shape out | kernel | GFLOP | time (ms) | GFLOP/s | % of peak |\n"
    << "| ---: | --- | --- | --- | --- | ---: | ---: | ---: | ---: |\n";
  Sums s;
  for (size_t i = 0; i < r.graph.nodes.size(); ++i) {
    const Node& nd = r.graph.nodes[i];
    ex.enqueue_node(i);  // warm-up
    d.queue().finish();
    std::vector<double> times;
    for (int k = 0; k < std::max(3, repeats); ++k) {
      const auto t0 = Clock::now();
      ex.enqueue_node(i);
      d.queue().finish();
      times.push_back(seconds_since(t0));
    }
    std::sort(times.begin(), times.end());
    const double t = times[times.size() / 2], flops = r.graph.node_flops(nd);
    s.total += t;
    if (is_main_conv(nd)) {
      s.main += t;
      s.main_flops += flops;
    }
    if (is_other(nd)) s.other += t;
    const TensorDef& out = r.graph.tensors[nd.output.tensor];
    std::ostringstream shape, kernel;
    shape << out.segments[std::max(0, nd.output.segment)].channels << "x" << out.h << "x" << out.w;
    if (has_weights(nd.kind))
      kernel << nd.cin << "->" << nd.cout << " " << nd.kernel << "x" << nd.kernel << "/"
             << nd.stride;
    const double gflops = flops > 0 ? flops / t / 1e9 : 0;
    o << "| " << i << " | " << (nd.name.empty() ? out.name : nd.name) << " | "
      << op_def(nd.kind).name << " | " << shape.str() << " | " << kernel.str() << " | "
      << std::fixed << std::setprecision(3) << flops / 1e9 << " | " << std::setprecision(2)
      << t * 1e3 << " | " << std::setprecision(0) << gflops << " | "
      << (flops > 0 ? 100 * gflops / peak.all : 0) << " |\n";
  }
  const double main_gflops = s.main_flops / s.main / 1e9;
  o << "\nSum of layers: " << std::fixed << std::setprecision(1) << s.total * 1e3
    << " ms. 3x3 stride-1 convolutions with 32 or more channels: " << s.main * 1e3 << " ms at "
    << std::setprecision(0) << main_gflops << " GFLOP/s (" << 100 * main_gflops / peak.all
    << "% of peak). Up-convolutions, heads, CAM-Conv maps and input: " << std::setprecision(1)
    << s.other * 1e3 << " ms (" << std::setprecision(0) << 100 * s.other / s.total
    << "% of the sum).\n";
  return o.str();
}

}  // namespace camdepth::bench
