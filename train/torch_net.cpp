#include "train/torch_net.h"

#include <set>

#include "engine/error.h"

namespace camdepth::train {

torch::Tensor to_tensor(const StoredTensor& t) {
  std::vector<int64_t> shape(t.shape.begin(), t.shape.end());
  return torch::from_blob(const_cast<float*>(t.values.data()), shape, torch::kFloat32).clone();
}

TorchNet::TorchNet(const Model& m) : model_(m) {
  for (const auto& [name, t] : m.tensors) {
    torch::Tensor v = to_tensor(t);
    if (name.find("running_") == std::string::npos) v.set_requires_grad(true);
    params_[name] = v;
  }
  model_.tensors.clear();
}

void TorchNet::freeze_encoder() {
  bool any = false;
  for (auto& [name, t] : params_)
    if (is_encoder_tensor(name)) {
      t.set_requires_grad(false);
      any = true;
    }
  if (!any)
    fail(ErrorKind::kInvalidArgument, "'" + model_.arch.name + "' has no encoder to freeze");
  frozen_encoder_ = true;
}

std::vector<torch::Tensor> TorchNet::trainable() const {
  std::vector<torch::Tensor> out;
  for (const auto& [name, t] : params_)
    if (t.requires_grad()) out.push_back(t);
  return out;
}

Model TorchNet::to_model(const std::map<std::string, torch::Tensor>& weights) const {
  Model m = model_;
  for (const auto& [name, t] : weights) {
    const torch::Tensor c = t.detach().contiguous().to(torch::kFloat32);
    StoredTensor s;
    for (int64_t d : c.sizes()) s.shape.push_back(int(d));
    s.values.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
    m.tensors[name] = std::move(s);
  }
  return m;
}

std::vector<std::string> encoder_skip_nodes(const Graph& g) {
  std::vector<bool> read_outside(g.tensors.size(), false);
  for (const Node& nd : g.nodes)
    if (!is_encoder_tensor(nd.name))
      for (const View& v : {nd.input, nd.residual})
        if (v.tensor >= 0) read_outside[v.tensor] = true;
  std::vector<std::string> skips;
  for (const Node& nd : g.nodes)
    if (is_encoder_tensor(nd.name) && read_outside[nd.output.tensor]) skips.push_back(nd.name);
  return skips;
}

std::vector<torch::Tensor> TorchNet::forward(const Graph& g, const torch::Tensor& rgb,
                                             const std::vector<Intrinsics>& k,
                                             std::map<std::string, torch::Tensor>* skips) {
  return run(g, rgb, k, false, skips);
}

std::map<std::string, torch::Tensor> TorchNet::encoder_skips(const Graph& g,
                                                             const torch::Tensor& rgb,
                                                             const std::vector<Intrinsics>& k) {
  std::map<std::string, torch::Tensor> skips;
  run(g, rgb, k, true, &skips);
  return skips;
}

std::vector<torch::Tensor> TorchNet::run(const Graph& g, const torch::Tensor& rgb,
                                         const std::vector<Intrinsics>& k, bool encoder_only,
                                         std::map<std::string, torch::Tensor>* skips) {
  size_t last_node = g.nodes.size();
  if (encoder_only) {
    last_node = 0;
    for (size_t i = 0; i < g.nodes.size(); ++i)
      if (is_encoder_tensor(g.nodes[i].name)) last_node = i + 1;
  }
  std::set<std::string> wanted;
  if (skips)
    for (const std::string& name : encoder_skip_nodes(g)) wanted.insert(name);
  std::vector<std::vector<torch::Tensor>> seg(g.tensors.size());
  for (size_t t = 0; t < g.tensors.size(); ++t) seg[t].resize(g.tensors[t].segments.size());
  auto read = [&](View v) {
    if (v.segment >= 0) return seg[v.tensor][v.segment];
    return seg[v.tensor].size() == 1 ? seg[v.tensor][0] : torch::cat(seg[v.tensor], 1);
  };
  const Architecture& a = g.arch;
  torch::Tensor depth_scale = torch::ones({g.n});
  if (a.focal_normalization)
    for (int i = 0; i < g.n; ++i)
      depth_scale[i] = float(*a.focal_normalization / k[i].mean_focal());
  for (size_t i = 0; i < last_node; ++i) {
    const Node& nd = g.nodes[i];
    const TorchOpArgs args{
        g,
        nd,
        nd.input.tensor >= 0 ? read(nd.input) : torch::Tensor(),
        nd.residual.tensor >= 0 ? read(nd.residual) : torch::Tensor(),
        params_,
        rgb,
        k,
        depth_scale,
        training_ && !frozen_bn_ && !(frozen_encoder_ && is_encoder_tensor(nd.name))};
    seg[nd.output.tensor][nd.output.segment] = torch_form(nd.kind)(args);
    if (wanted.count(nd.name)) (*skips)[nd.name] = seg[nd.output.tensor][nd.output.segment];
  }
  if (encoder_only) return {};  // its callers want the skips alone: no whole tensors to join
  std::vector<torch::Tensor> whole(g.tensors.size());
  for (size_t t = 0; t < g.tensors.size(); ++t) {
    bool complete = true;
    for (const auto& s : seg[t]) complete &= s.defined();
    if (complete) whole[t] = read({int(t), -1});
  }
  return whole;
}

}  // namespace camdepth::train
