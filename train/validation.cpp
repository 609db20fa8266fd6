#include "train/validation.h"

#include "engine/engine.h"
#include "eval/metrics.h"

namespace camdepth::train {

nlohmann::json validate(const std::string& model_path, const std::vector<ValidationSet>& sets,
                        const ValidationOptions& o) {
  const auto engine = Engine::create(model_path, EngineOptions{});
  eval::Protocol p;
  p.min_depth = o.min_depth;
  p.max_depth = o.max_depth;
  nlohmann::json out = nlohmann::json::object();
  for (const ValidationSet& set : sets) {
    eval::Accumulator acc;
    const size_t n = o.limit ? std::min(o.limit, set.dataset->size()) : set.dataset->size();
    for (size_t i = 0; i < n; ++i) {
      const data::Sample s = set.dataset->get(i);
      eval::Metrics m;
      if (eval::image_metrics(eval::depth_from_inverse(engine->predict(s.rgb, s.k).inverse_depth),
                              s.depth, p, m))
        acc.add(set.name, m);
    }
    const eval::Metrics mean = acc.overall();
    out[set.name] = {{"abs_rel", mean.abs_rel},
                     {"sc_inv", mean.sc_inv},
                     {"d1", mean.d1},
                     {"images", mean.images}};
  }
  return out;
}

}  // namespace camdepth::train
