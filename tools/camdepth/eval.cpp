// camdepth eval: a model through the engine over data sets, with the usual depth metrics.
#include <fstream>
#include <iostream>
#include <sstream>

#include "data/sample.h"
#include "engine/engine.h"
#include "eval/metrics.h"
#include "tools/camdepth/commands.h"

namespace camdepth::cli {
namespace {

int eval(const Args& a) {
  eval::Protocol p = eval::preset(a.get("preset", "none"));
  if (a.has("min-depth")) p.min_depth = a.number("min-depth");
  if (a.has("max-depth")) p.max_depth = a.number("max-depth");
  if (!(p.min_depth > 0) || !(p.max_depth > p.min_depth))
    throw UsageError("need 0 < min-depth < max-depth");
  if (a.has("crop")) {
    const std::string c = a.get("crop");
    if (c == "none")
      p.crop = eval::Protocol::Crop::kNone;
    else if (c == "eigen")
      p.crop = eval::Protocol::Crop::kEigen;
    else if (c == "garg")
      p.crop = eval::Protocol::Crop::kGarg;
    else
      throw UsageError("--crop is none, eigen or garg");
  }
  const size_t limit = a.has("limit") ? size_t(a.integer("limit", 1, 1 << 30)) : SIZE_MAX;
  const double constant = a.has("constant-depth") ? a.number("constant-depth") : 2.5;
  if (!(constant > 0)) throw UsageError("--constant-depth must be > 0");
  EngineOptions opt;
  opt.device = a.get("device");
  opt.cache_dir = a.get("cache-dir");
  if (a.has("longest-side")) opt.resolution.longest_side = int(a.number("longest-side"));
  const auto engine = Engine::create(a.need("model"), opt);
  const auto ds = data::open_dataset(a.need("data"));
  eval::Accumulator acc;
  // The floors a model has to beat: one depth for every pixel of every image, and the true
  // median depth of each image for all its pixels (an oracle of the image's scale).
  eval::Accumulator constant_floor, median_oracle;
  nlohmann::json per_image = nlohmann::json::array();  // for paired comparisons of models
  const size_t n = std::min(limit, ds->size());
  for (size_t i = 0; i < n; ++i) {
    const data::Sample s = ds->get(i);
    const cv::Mat depth = eval::depth_from_inverse(engine->predict(s.rgb, s.k).inverse_depth);
    eval::Metrics m;
    if (eval::image_metrics(depth, s.depth, p, m)) {
      acc.add(s.camera, m);
      eval::Metrics floor;
      eval::image_metrics(cv::Mat(s.depth.size(), CV_32F, cv::Scalar(constant)), s.depth, p, floor);
      constant_floor.add(s.camera, floor);
      const double median = eval::median_valid_depth(s.depth, p);
      eval::image_metrics(cv::Mat(s.depth.size(), CV_32F, cv::Scalar(median)), s.depth, p, floor);
      median_oracle.add(s.camera, floor);
      nlohmann::json one = eval::to_json(m);
      one.erase("images");
      one["name"] = s.name;
      one["camera"] = s.camera;
      per_image.push_back(std::move(one));
    }
    std::cerr << "\r" << i + 1 << "/" << n << std::flush;
  }
  std::cerr << "\n";
  if (acc.overall().images == 0) {
    std::cerr << "camdepth: no image had valid ground truth in the evaluated range\n";
    return 1;
  }
  nlohmann::json j = {{"model", engine->info().model_id},
                      {"data", ds->description()},
                      {"protocol", {{"min_depth", p.min_depth}, {"max_depth", p.max_depth}}},
                      {"overall", eval::to_json(acc.overall())},
                      {"images", per_image}};
  for (const auto& [g, s] : acc.groups())
    j["cameras"][g] = eval::to_json(eval::Accumulator::mean(s));
  std::ostringstream constant_text;
  constant_text << "constant " << constant << " m";
  const std::string constant_name = constant_text.str();
  for (const auto& [name, floor] : {std::pair{constant_name, &constant_floor},
                                    std::pair{std::string("median oracle"), &median_oracle}}) {
    nlohmann::json f = {{"name", name}, {"overall", eval::to_json(floor->overall())}};
    for (const auto& [g, s] : floor->groups())
      f["cameras"][g] = eval::to_json(eval::Accumulator::mean(s));
    j["floors"].push_back(f);
  }
  const std::string md = eval::markdown_table(acc) + "\nFloors: " + constant_name +
                         " everywhere, and each image's true median depth everywhere (an oracle "
                         "of its scale).\n\n" +
                         eval::markdown_table(constant_floor, constant_name) + "\n" +
                         eval::markdown_table(median_oracle, "median oracle");
  std::cout << md;
  if (a.has("json")) std::ofstream(a.get("json")) << j.dump(2) << "\n";
  if (a.has("markdown")) std::ofstream(a.get("markdown")) << md;
  return 0;
}

}  // namespace

Command eval_command() {
  return {
      "eval",
      "score a model on an RGB-D data set, beside a constant guess and the median oracle",
      "",
      {},
      {{"model", "M.safetensors", "the model file", true},
       data_option(),
       {"preset",
        "NAME",
        "a benchmark's depth range and crop (none)",
        false,
        false,
        {"nyu", "kitti", "none"}},
       {"min-depth", "A", "the nearest depth scored, in metres"},
       {"max-depth", "B", "the farthest depth scored, in metres"},
       {"crop", "NAME", "the part of each image scored", false, false, {"none", "eigen", "garg"}},
       limit_option(),
       device_option(),
       cache_dir_option(),
       longest_side_option(),
       {"constant-depth", "M", "the depth of the constant guess, in metres (2.5)"},
       json_option(),
       markdown_option()},
      eval};
}

}  // namespace camdepth::cli
