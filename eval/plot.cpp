#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

namespace camdepth::eval {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kInk(40, 40, 40), kGrid(225, 225, 225);

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  double map(double v) const {  // to 0..1
    const double a = log ? std::log10(lo) : lo, b = log ? std::log10(hi) : hi;
    return ((log ? std::log10(v) : v) - a) / (b - a);
  }
};

// Round tick values covering the axis: 1-2-5 steps, or decades on a log axis.
std::vector<double> ticks(const Axis& a) {
  std::vector<double> out;
  if (a.log) {
    // 1-2-5 in each decade; a span of less than a decade takes the other digits too.
    for (const auto& digits :
         {std::vector<double>{1, 2, 5}, std::vector<double>{1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9}}) {
      out.clear();
      for (double d = std::pow(10, std::floor(std::log10(a.lo))); d <= a.hi * 1.0001; d *= 10)
        for (double m : digits)
          if (d * m >= a.lo * 0.9999 && d * m <= a.hi * 1.0001) out.push_back(d * m);
      if (out.size() >= 3) break;
    }
    return out;
  }
  const double raw = (a.hi - a.lo) / 6, mag = std::pow(10, std::floor(std::log10(raw)));
  const double step = raw / mag < 1.5   ? mag
                      : raw / mag < 3.5 ? 2 * mag
                      : raw / mag < 7.5 ? 5 * mag
                                        : 10 * mag;
  for (double v = std::ceil(a.lo / step) * step; v <= a.hi + step * 1e-6; v += step)
    out.push_back(std::abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

std::string label_of(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// The range of the finite (and, on a log axis, positive) values, widened when flat.
Axis fit(const std::vector<const std::vector<double>*>& values, bool log) {
  Axis a;
  a.log = log;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto* v : values)
    for (double x : *v)
      if (std::isfinite(x) && (!log || x > 0)) lo = std::min(lo, x), hi = std::max(hi, x);
  if (!std::isfinite(lo)) throw std::invalid_argument("the chart has no point to draw");
  if (hi <= lo) {
    const double pad = log ? 0 : std::max(std::abs(lo) * 0.1, 1e-6);
    lo = log ? lo / 2 : lo - pad;
    hi = log ? hi * 2 : hi + pad;
  } else if (!log) {
    const double pad = (hi - lo) * 0.05;
    lo -= pad;
    hi += pad;
  }
  a.lo = lo;
  a.hi = hi;
  return a;
}

void text(cv::Mat& m, const std::string& s, cv::Point at, double scale, int align = 0) {
  int base = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &base);
  if (align == 1) at.x -= size.width / 2;
  if (align == 2) at.x -= size.width;
  cv::putText(m, s, at, kFont, scale, kInk, 1, cv::LINE_AA);
}

}  // namespace

cv::Scalar series_colour(size_t i) {
  static const cv::Scalar palette[] = {{180, 119, 31},  {14, 127, 255},  {44, 160, 44},
                                       {40, 39, 214},   {189, 103, 148}, {75, 86, 140},
                                       {194, 119, 227}, {127, 127, 127}, {34, 189, 188}};
  return palette[i % (sizeof(palette) / sizeof(palette[0]))];
}

cv::Mat draw_chart(const Chart& chart, cv::Size size) {
  std::vector<const std::vector<double>*> xs, ys;
  for (const Series& s : chart.series) xs.push_back(&s.x), ys.push_back(&s.y);
  const Axis ax = fit(xs, chart.log_x), ay = fit(ys, chart.log_y);
  // The legend goes below the axes, a row per series, so that it never hides a curve.
  const int legend = int(chart.series.size()) * 16 + 8;
  cv::Mat m(cv::Size(size.width, size.height + legend), CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Rect plot(70, 36, size.width - 70 - 16, size.height - 36 - 52);
  auto px = [&](double x) { return plot.x + int(std::lround(ax.map(x) * plot.width)); };
  auto py = [&](double y) {
    return plot.y + plot.height - int(std::lround(ay.map(y) * plot.height));
  };
  for (double t : ticks(ax)) {
    cv::line(m, {px(t), plot.y}, {px(t), plot.y + plot.height}, kGrid, 1);
    text(m, label_of(t), {px(t), plot.y + plot.height + 16}, 0.4, 1);
  }
  for (double t : ticks(ay)) {
    cv::line(m, {plot.x, py(t)}, {plot.x + plot.width, py(t)}, kGrid, 1);
    text(m, label_of(t), {plot.x - 6, py(t) + 4}, 0.4, 2);
  }
  cv::rectangle(m, plot, kInk, 1);
  text(m, chart.title, {size.width / 2, 22}, 0.55, 1);
  text(m, chart.x_label, {plot.x + plot.width / 2, size.height - 14}, 0.45, 1);
  cv::Mat side(cv::Size(plot.height, 24), CV_8UC3, cv::Scalar(255, 255, 255));
  text(side, chart.y_label, {plot.height / 2, 17}, 0.45, 1);
  cv::rotate(side, side, cv::ROTATE_90_COUNTERCLOCKWISE);
  side.copyTo(m(cv::Rect(4, plot.y, 24, plot.height)));
  for (size_t i = 0; i < chart.series.size(); ++i) {
    const Series& s = chart.series[i];
    const cv::Scalar colour = series_colour(i);
    cv::Point last;
    bool have_last = false;
    for (size_t k = 0; k < std::min(s.x.size(), s.y.size()); ++k) {
      const bool ok = std::isfinite(s.x[k]) && std::isfinite(s.y[k]) && (!ax.log || s.x[k] > 0) &&
                      (!ay.log || s.y[k] > 0);
      if (!ok) {
        have_last = false;
        continue;
      }
      const cv::Point p(px(s.x[k]), py(s.y[k]));
      if (have_last) cv::line(m, last, p, colour, 2, cv::LINE_AA);
      if (s.markers) cv::circle(m, p, 3, colour, cv::FILLED, cv::LINE_AA);
      last = p;
      have_last = true;
    }
  }
  for (size_t i = 0; i < chart.series.size(); ++i) {
    const int y = size.height + 4 + int(i) * 16;
    cv::line(m, {plot.x, y}, {plot.x + 22, y}, series_colour(i), 2, cv::LINE_AA);
    text(m, chart.series[i].label, {plot.x + 28, y + 4}, 0.42);
  }
  return m;
}

cv::Mat draw_sheet(const std::vector<cv::Mat>& images, const std::vector<std::string>& captions,
                   int columns, cv::Size tile) {
  if (images.empty() || columns < 1) throw std::invalid_argument("a sheet needs images");
  const int rows = (int(images.size()) + columns - 1) / columns, caption = 20;
  cv::Mat sheet(rows * (tile.height + caption), columns * tile.width, CV_8UC3,
                cv::Scalar(255, 255, 255));
  for (size_t i = 0; i < images.size(); ++i) {
    const int r = int(i) / columns, c = int(i) % columns;
    cv::Mat scaled;
    cv::resize(images[i], scaled, tile, 0, 0, cv::INTER_AREA);
    if (scaled.channels() == 1) cv::cvtColor(scaled, scaled, cv::COLOR_GRAY2BGR);
    scaled.copyTo(sheet(
        cv::Rect(c * tile.width, r * (tile.height + caption) + caption, tile.width, tile.height)));
    if (i < captions.size())
      text(sheet, captions[i], {c * tile.width + tile.width / 2, r * (tile.height + caption) + 15},
           0.42, 1);
  }
  return sheet;
}

cv::Mat colour_depth(const cv::Mat& depth, double near, double far) {
  cv::Mat scaled(depth.size(), CV_8U);
  const double a = std::log(near), b = std::log(far);
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) {
      const float d = depth.at<float>(y, x);
      const double t = d > 0 ? (std::log(std::clamp(double(d), near, far)) - a) / (b - a) : 0;
      scaled.at<uint8_t>(y, x) = uint8_t(std::lround(255 * (1 - t)));  // near: red
    }
  cv::Mat colour;
  cv::applyColorMap(scaled, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), depth <= 0);
  return colour;
}

}  // namespace camdepth::eval
