// camdepth plot-training: the curves of camdepth-train's logs as a PNG: the loss (a moving
// mean) over steps, and each validation set's abs.rel over steps where the runs validated.
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "eval/plot.h"
#include "tools/camdepth/commands.h"

namespace camdepth::cli {
namespace {

struct RunLog {
  std::string label;
  std::vector<double> step, loss;
  std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> validation;
};

// A resumed run logs again the steps after its last checkpoint: the later lines count.
void drop_from(double step, std::vector<double>& steps, std::vector<double>& values) {
  while (!steps.empty() && steps.back() >= step) {
    steps.pop_back();
    values.pop_back();
  }
}

RunLog read_log(const std::string& path, const std::string& label) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  RunLog r;
  r.label = label;
  std::string line;
  for (size_t number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception&) {
      // A run killed mid-line leaves a partial last line; anything else is not a log.
      if (in.peek() == EOF) break;
      throw UsageError(path + ": line " + std::to_string(number) + " is not JSON");
    }
    if (!j.contains("step")) continue;
    const double step = j.at("step").get<double>();
    if (j.contains("validation")) {
      for (const auto& [name, m] : j.at("validation").items()) {
        auto& series = r.validation[name];
        drop_from(step, series.first, series.second);
        series.first.push_back(step);
        series.second.push_back(m.at("abs_rel").get<double>());
      }
    } else if (j.contains("loss")) {
      drop_from(step, r.step, r.loss);
      r.step.push_back(step);
      r.loss.push_back(j.at("loss").get<double>());
    }
  }
  if (r.step.empty()) throw UsageError(path + ": no training steps in the log");
  return r;
}

// Mean over the trailing `window` steps, so that noisy per-step losses show their trend the
// same way whether a log has every step or every 20th.
std::vector<double> moving_mean(const std::vector<double>& steps, const std::vector<double>& v,
                                double window) {
  std::vector<double> out(v.size());
  double sum = 0;
  size_t first = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    sum += v[i];
    while (steps[first] <= steps[i] - window) sum -= v[first++];
    out[i] = sum / double(i + 1 - first);
  }
  return out;
}

int plot_training(const Args& a) {
  const std::vector<std::string> logs = a.all("log"), labels = a.all("label");
  if (logs.empty()) throw UsageError("--log RUN/log.jsonl is required (repeat it to compare)");
  if (!labels.empty() && labels.size() != logs.size())
    throw UsageError("give one --label per --log, or none");
  const std::string out = a.need("out");
  const size_t smooth = a.has("smooth") ? size_t(a.integer("smooth", 1, 1000000)) : 200;
  std::vector<RunLog> runs;
  for (size_t i = 0; i < logs.size(); ++i)
    runs.push_back(read_log(logs[i], labels.empty() ? logs[i] : labels[i]));

  eval::Chart loss;
  loss.title = a.get("title", "Training") + ": loss, mean over the last " + std::to_string(smooth) +
               " steps";
  loss.x_label = "step";
  loss.y_label = "loss";
  loss.log_y = true;
  eval::Chart val;
  val.title = "Validation: metric abs.rel on held-out frames";
  val.x_label = "step";
  val.y_label = "abs.rel";
  for (const RunLog& r : runs) {
    loss.series.push_back({r.label, r.step, moving_mean(r.step, r.loss, double(smooth))});
    for (const auto& [name, series] : r.validation)
      val.series.push_back(
          {(runs.size() > 1 ? r.label + ": " : "") + name, series.first, series.second, true});
  }
  cv::Mat figure = eval::draw_chart(loss, {960, 400});
  if (!val.series.empty()) cv::vconcat(figure, eval::draw_chart(val, {960, 400}), figure);
  if (!cv::imwrite(out, figure)) throw std::runtime_error("cannot write " + out);
  std::cout << "wrote " << out << " (" << runs.size() << " runs, " << val.series.size()
            << " validation curves)\n";
  return 0;
}

}  // namespace

Command plot_training_command() {
  return {"plot-training",
          "the loss and validation curves of training runs",
          "",
          {},
          {{"log", "RUN/log.jsonl", "a run's log; repeat it to compare runs", true, true},
           {"label", "NAME", "a run's name in the legend, one per --log", false, true},
           {"out", "FILE.png", "the chart", true},
           {"smooth", "N", "the loss is the mean over the last N steps (200)"},
           {"title", "T", "the chart's title"}},
          plot_training};
}

}  // namespace camdepth::cli
