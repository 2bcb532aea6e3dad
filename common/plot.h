#pragma once

// Line plots of training curves, drawn with OpenCV (no plotting library in Debian's C++ set).

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace bbc {

struct Curve {
  std::string name;
  std::vector<double> x, y;
};

// A horizontal reference line across the panel (e.g. a baseline's value), drawn dashed.
struct ReferenceLine {
  std::string name;
  double y = 0;
};

struct PlotOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  // Plots log10(y) of positive values; the ticks are labelled with y itself.
  bool log_y = false;
  std::vector<ReferenceLine> references;
  cv::Size size = cv::Size(720, 380);
};

// One panel: a title, axes with ticks at round values and tick labels, axis labels, one
// coloured line per curve and a dashed line per reference, a legend. Non-finite points are
// skipped.
cv::Mat PlotCurves(const std::vector<Curve>& curves, const PlotOptions& options);

// Round tick positions covering [lo, hi] (about `count` of them, steps 1, 2 or 5 × 10^k).
std::vector<double> NiceTicks(double lo, double hi, int count = 5);

}  // namespace bbc
