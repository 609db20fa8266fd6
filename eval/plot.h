#pragma once
// Line charts and image sheets drawn with OpenCV, for the figures in docs/ (training curves,
// depth statistics, renders beside their depth), so that each figure is remade by a command.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace camdepth::eval {

struct Series {
  std::string label;
  std::vector<double> x, y;  // points with a non-finite coordinate are gaps
  bool markers = false;      // dots at the points as well as the line
};

struct Chart {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;
  std::vector<Series> series;
};

// The chart on a white canvas of `size`, axes fitted to the data with round ticks, and a
// legend below it (16 pixels a series, added to the height). Throws std::invalid_argument
// when no series has a point to draw.
cv::Mat draw_chart(const Chart& chart, cv::Size size);

// Images side by side, `columns` to a row, each under its caption, scaled to `tile`.
cv::Mat draw_sheet(const std::vector<cv::Mat>& images, const std::vector<std::string>& captions,
                   int columns, cv::Size tile);

// A depth map (metres, 0 invalid) in colour, near red to far blue on a log scale between
// `near` and `far`; invalid pixels black.
cv::Mat colour_depth(const cv::Mat& depth, double near, double far);

// The colour of series `i` in draw_chart, for figures that match it.
cv::Scalar series_colour(size_t i);

}  // namespace camdepth::eval
