#include "common/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace bbc {

std::vector<double> NiceTicks(double lo, double hi, int count) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return ticks;
  const double raw = (hi - lo) / std::max(1, count);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return ticks;
}

namespace {

const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kColors[] = {{200, 60, 30}, {40, 140, 40}, {30, 60, 200}, {160, 40, 160}, {20, 160, 200}, {90, 90, 90}};

void Text(cv::Mat& image, const std::string& text, cv::Point at, double scale, const cv::Scalar& color) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, 1, cv::LINE_AA);
}

int TextWidth(const std::string& text, double scale) {
  int baseline = 0;
  return cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline).width;
}

std::string TickLabel(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", v);
  return text;
}

void DashedLine(cv::Mat& image, cv::Point a, cv::Point b, const cv::Scalar& color) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  for (double s = 0; s < length; s += 10) {
    const double e = std::min(s + 6, length);
    const cv::Point p(a.x + static_cast<int>((b.x - a.x) * s / length), a.y + static_cast<int>((b.y - a.y) * s / length));
    const cv::Point q(a.x + static_cast<int>((b.x - a.x) * e / length), a.y + static_cast<int>((b.y - a.y) * e / length));
    cv::line(image, p, q, color, 1, cv::LINE_AA);
  }
}

}  // namespace

cv::Mat PlotCurves(const std::vector<Curve>& curves, const PlotOptions& options) {
  const cv::Size size = options.size;
  cv::Mat image(size, CV_8UC3, cv::Scalar(255, 255, 255));
  // The legend sits right of the axes, outside the data.
  int legend_width = 0;
  for (const Curve& c : curves) legend_width = std::max(legend_width, TextWidth(c.name, 0.42));
  for (const ReferenceLine& r : options.references) legend_width = std::max(legend_width, TextWidth(r.name, 0.42));
  const int entries = static_cast<int>(curves.size() + options.references.size());
  const int left = 78, right = entries > 0 ? legend_width + 50 : 16, top = 30, bottom = 50;
  const cv::Rect area(left, top, std::max(40, size.width - left - right), size.height - top - bottom);
  const cv::Rect legend_box(area.x + area.width + 8, area.y, legend_width + 38, 16 * entries + 6);
  const bool log_y = options.log_y;
  const auto value = [log_y](double y) { return log_y ? (y > 0 ? std::log10(y) : NAN) : y; };
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const Curve& c : curves) {
    for (size_t i = 0; i < c.x.size() && i < c.y.size(); ++i) {
      const double y = value(c.y[i]);
      if (!std::isfinite(c.x[i]) || !std::isfinite(y)) continue;
      x0 = std::min(x0, c.x[i]), x1 = std::max(x1, c.x[i]);
      y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  }
  for (const ReferenceLine& r : options.references) {
    const double y = value(r.y);
    if (std::isfinite(y)) y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  Text(image, options.title, {left, 20}, 0.55, kBlack);
  Text(image, options.x_label, {left + area.width / 2 - TextWidth(options.x_label, 0.45) / 2, size.height - 8}, 0.45, kBlack);
  if (!options.y_label.empty()) {
    // The y label, rotated to run up the left edge.
    const int w = TextWidth(options.y_label, 0.45);
    cv::Mat label(18, w + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    Text(label, options.y_label, {2, 13}, 0.45, kBlack);
    cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int y = std::max(0, top + area.height / 2 - label.rows / 2);
    const int h = std::min(label.rows, size.height - y);
    label(cv::Rect(0, 0, label.cols, h)).copyTo(image(cv::Rect(2, y, label.cols, h)));
  }
  if (x0 > x1) {
    cv::rectangle(image, area, kBlack, 1);
    return image;
  }
  if (x1 == x0) x0 -= 0.5, x1 += 0.5;
  if (y1 == y0) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad, y1 += pad;
  const auto px = [&](double x) { return area.x + static_cast<int>(std::lround((x - x0) / (x1 - x0) * area.width)); };
  const auto py = [&](double y) {
    return area.y + area.height - static_cast<int>(std::lround((y - y0) / (y1 - y0) * area.height));
  };
  // Ticks: on a log axis at the decades (or at 1-2-5 steps of the log when under a decade).
  std::vector<double> y_ticks = NiceTicks(y0, y1);
  if (log_y) {
    // Decades; under three of them also 2× and 5×, under one every integer mantissa.
    const double span = y1 - y0;
    const std::vector<double> mantissas = span >= 3 ? std::vector<double>{1} : span >= 1 ? std::vector<double>{1, 2, 5}
                                                                          : std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9};
    y_ticks.clear();
    for (double d = std::floor(y0); d <= y1; d += 1.0) {
      for (double m : mantissas) {
        const double t = d + std::log10(m);
        if (t >= y0 && t <= y1) y_ticks.push_back(t);
      }
    }
  }
  for (double t : NiceTicks(x0, x1, 6)) {
    const int x = px(t);
    cv::line(image, {x, area.y}, {x, area.y + area.height}, kGrid, 1);
    cv::line(image, {x, area.y + area.height}, {x, area.y + area.height + 5}, kBlack, 1);
    const std::string label = TickLabel(t);
    Text(image, label, {x - TextWidth(label, 0.4) / 2, area.y + area.height + 19}, 0.4, kBlack);
  }
  for (double t : y_ticks) {
    const int y = py(t);
    cv::line(image, {area.x, y}, {area.x + area.width, y}, kGrid, 1);
    cv::line(image, {area.x - 5, y}, {area.x, y}, kBlack, 1);
    const std::string label = TickLabel(log_y ? std::pow(10.0, t) : t);
    Text(image, label, {area.x - 8 - TextWidth(label, 0.4), y + 4}, 0.4, kBlack);
  }
  cv::rectangle(image, area, kBlack, 1);
  struct LegendEntry {
    std::string name;
    cv::Scalar color;
    bool dashed;
  };
  std::vector<LegendEntry> legend;
  cv::Mat plot = image(area);
  for (size_t k = 0; k < curves.size(); ++k) {
    const Curve& c = curves[k];
    const cv::Scalar color = kColors[k % 6];
    std::vector<cv::Point> points;
    for (size_t i = 0; i < c.x.size() && i < c.y.size(); ++i) {
      const double y = value(c.y[i]);
      if (!std::isfinite(c.x[i]) || !std::isfinite(y)) continue;
      points.emplace_back(px(c.x[i]) - area.x, py(y) - area.y);
    }
    if (points.size() == 1) cv::circle(plot, points[0], 3, color, cv::FILLED);
    if (points.size() > 1) cv::polylines(plot, points, false, color, 1, cv::LINE_AA);
    legend.push_back({c.name, color, false});
  }
  for (size_t k = 0; k < options.references.size(); ++k) {
    const ReferenceLine& r = options.references[k];
    const double y = value(r.y);
    if (!std::isfinite(y)) continue;
    const cv::Scalar color = kColors[(curves.size() + k) % 6];
    DashedLine(image, {area.x, py(y)}, {area.x + area.width, py(y)}, color);
    legend.push_back({r.name, color, true});
  }
  if (!legend.empty()) {
    cv::rectangle(image, legend_box, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::rectangle(image, legend_box, kGrid, 1);
  }
  for (size_t k = 0; k < legend.size(); ++k) {
    const int y = legend_box.y + 15 + 16 * static_cast<int>(k);
    const int x = legend_box.x + 6;
    if (legend[k].dashed) {
      DashedLine(image, {x, y - 4}, {x + 22, y - 4}, legend[k].color);
    } else {
      cv::line(image, {x, y - 4}, {x + 22, y - 4}, legend[k].color, 2, cv::LINE_AA);
    }
    Text(image, legend[k].name, {x + 28, y}, 0.42, legend[k].color);
  }
  return image;
}

}  // namespace bbc
