// camdepth depth-stats: how far the surfaces of data sets are (median depth, the share nearer
// than 1 m, the histogram), to set renders beside real cameras; tables and a figure.
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <tuple>

#include "data/sample.h"
#include "eval/plot.h"
#include "tools/camdepth/commands.h"

namespace camdepth::cli {
namespace {

// Depths on a fine log scale: medians to 0.2% without keeping every pixel.
class DepthHistogram {
 public:
  static constexpr double kLo = 0.05, kHi = 50;
  static constexpr int kBins = 3000;

  void add(double d) {
    if (!(d > 0)) return;
    const double t = std::log(d / kLo) / std::log(kHi / kLo);
    ++counts_[size_t(std::clamp(int(t * kBins), 0, kBins - 1))];
    ++total_;
    if (d < 1) ++near_;
  }
  size_t total() const { return total_; }
  double near_fraction() const { return total_ ? double(near_) / double(total_) : 0; }
  double quantile(double q) const {
    const double target = q * double(total_);
    double seen = 0;
    for (int b = 0; b < kBins; ++b) {
      seen += double(counts_[size_t(b)]);
      if (seen >= target) return centre(b);
    }
    return kHi;
  }
  // The share of pixels in `bins` equal log-spaced bins between lo and hi, per bin.
  std::vector<double> coarse(double lo, double hi, int bins, std::vector<double>& centres) const {
    std::vector<double> out(size_t(bins), 0);
    centres.clear();
    for (int c = 0; c < bins; ++c) centres.push_back(lo * std::pow(hi / lo, (c + 0.5) / bins));
    for (int b = 0; b < kBins; ++b) {
      const double d = centre(b);
      if (d < lo || d >= hi || !counts_[size_t(b)]) continue;
      const int c = std::min(bins - 1, int(std::log(d / lo) / std::log(hi / lo) * bins));
      out[size_t(c)] += double(counts_[size_t(b)]) / double(std::max<size_t>(total_, 1));
    }
    return out;
  }

 private:
  static double centre(int b) { return kLo * std::pow(kHi / kLo, (b + 0.5) / kBins); }
  std::vector<size_t> counts_ = std::vector<size_t>(kBins, 0);
  size_t total_ = 0, near_ = 0;
};

struct SourceStats {
  std::string name, spec;
  size_t frames = 0;
  DepthHistogram pixels;
  std::vector<double> frame_medians;
};

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

SourceStats measure(const std::string& named_spec, size_t limit, double lo, double hi) {
  SourceStats s;
  std::tie(s.name, s.spec) = data::split_named_spec(named_spec);
  if (s.name.empty()) s.name = s.spec;
  const auto ds = data::open_dataset(s.spec);
  const size_t n = std::min(limit, ds->size());
  if (n == 0) throw UsageError(s.spec + " holds no frames");
  for (size_t i = 0; i < n; ++i) {
    const data::Sample sample = ds->get(i);
    DepthHistogram frame;
    for (int y = 0; y < sample.depth.rows; ++y)
      for (int x = 0; x < sample.depth.cols; ++x) {
        const double d = sample.depth.at<float>(y, x);
        if (d < lo || d > hi) continue;
        s.pixels.add(d);
        frame.add(d);
      }
    if (frame.total()) s.frame_medians.push_back(frame.quantile(0.5));
    ++s.frames;
  }
  return s;
}

std::string fixed(double v, int digits) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v;
  return o.str();
}

int depth_stats(const Args& a) {
  const std::vector<std::string> specs = a.all("data");
  if (specs.empty()) throw UsageError("--data [NAME=]SPEC is required (repeat it to compare)");
  const size_t limit = a.has("limit") ? size_t(a.integer("limit", 1, 1 << 30)) : SIZE_MAX;
  const double lo = a.has("min-depth") ? a.number("min-depth") : 0.1;
  const double hi = a.has("max-depth") ? a.number("max-depth") : 20;
  if (!(lo > 0) || !(hi > lo)) throw UsageError("need 0 < min-depth < max-depth");
  std::vector<SourceStats> stats;
  for (const std::string& spec : specs) stats.push_back(measure(spec, limit, lo, hi));

  nlohmann::json out = nlohmann::json::array();
  std::ostringstream md;
  md << "| source | frames | median depth (m) | median of frame medians (m) | nearer than 1 m | "
        "10th-90th percentile (m) |\n| --- | --- | --- | --- | --- | --- |\n";
  eval::Chart chart;
  chart.title = a.get("title", "Depth of the valid pixels");
  chart.x_label = "depth (m, log scale)";
  chart.y_label = "share of pixels per bin";
  chart.log_x = true;
  for (const SourceStats& s : stats) {
    std::vector<double> centres;
    const std::vector<double> shares =
        s.pixels.coarse(std::max(lo, 0.1), std::min(hi, 20.0), 36, centres);
    const double median = s.pixels.quantile(0.5);
    out.push_back({{"source", s.name},
                   {"spec", s.spec},
                   {"frames", s.frames},
                   {"pixels", s.pixels.total()},
                   {"median_depth", median},
                   {"median_of_frame_medians", median_of(s.frame_medians)},
                   {"near_fraction", s.pixels.near_fraction()},
                   {"p10", s.pixels.quantile(0.1)},
                   {"p90", s.pixels.quantile(0.9)},
                   {"histogram", {{"depth", centres}, {"share", shares}}}});
    md << "| " << s.name << " | " << s.frames << " | " << fixed(median, 2) << " | "
       << fixed(median_of(s.frame_medians), 2) << " | " << fixed(100 * s.pixels.near_fraction(), 1)
       << "% | " << fixed(s.pixels.quantile(0.1), 2) << "-" << fixed(s.pixels.quantile(0.9), 2)
       << " |\n";
    chart.series.push_back({s.name + " (median " + fixed(median, 2) + " m)", centres, shares});
  }
  std::cout << md.str();
  if (a.has("markdown")) std::ofstream(a.get("markdown")) << md.str();
  if (a.has("json")) std::ofstream(a.get("json")) << out.dump(2) << "\n";
  if (a.has("plot") && !cv::imwrite(a.get("plot"), eval::draw_chart(chart, {960, 460})))
    throw std::runtime_error("cannot write " + a.get("plot"));
  return 0;
}

}  // namespace

Command depth_stats_command() {
  return {"depth-stats",
          "the depth distribution of data sets: medians, percentiles and a histogram",
          "",
          {},
          {{"data", "[NAME=]KIND:PATH", "a data set, named in the table; repeat it to compare",
            true, true},
           limit_option(),
           {"min-depth", "A", "the nearest depth counted, in metres (0.1)"},
           {"max-depth", "B", "the farthest depth counted, in metres (20)"},
           {"plot", "FILE.png", "the histograms as a chart"},
           {"title", "T", "the chart's title"},
           json_option(),
           markdown_option()},
          depth_stats};
}

}  // namespace camdepth::cli
