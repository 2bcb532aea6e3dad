#include "slam_app/report.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/check.h"
#include "common/file_util.h"
#include "common/plot.h"
#include "imageio/image_io.h"

namespace bbc {

std::string HtmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

std::string HtmlTable(const std::vector<std::vector<std::string>>& rows) {
  if (rows.size() < 2) return "<p>(nothing measured)</p>\n";
  std::string html = "<table>\n<tr>";
  for (const std::string& h : rows[0]) html += "<th>" + HtmlEscape(h) + "</th>";
  html += "</tr>\n";
  for (size_t r = 1; r < rows.size(); ++r) {
    html += "<tr>";
    for (const std::string& c : rows[r]) html += "<td>" + HtmlEscape(c) + "</td>";
    html += "</tr>\n";
  }
  return html + "</table>\n";
}

// One row of the strip: image with the map points, confidence, depth before and after the
// optimization (one colour range), and the final error.
cv::Mat StripRow(const ReportKeyframe& kf) {
  cv::Mat image = kf.image.clone();
  for (const SparseDepthPoint& p : kf.points) {
    cv::circle(image, cv::Point(std::lround(p.u), std::lround(p.v)), 2, cv::Scalar(0, 255, 0), -1, cv::LINE_AA);
  }
  const cv::Mat& reference = kf.ground_truth.empty() ? kf.depth_final : kf.ground_truth;
  double lo = Percentile(reference, 0.02, true), hi = Percentile(reference, 0.98, true);
  if (!(hi > lo)) hi = lo + 1;
  std::vector<cv::Mat> tiles;
  const std::string id = "keyframe " + std::to_string(kf.index);
  tiles.push_back(LabelledTile(image, id + ": image, map points"));
  tiles.push_back(kf.confidence.empty()
                      ? LabelledTile(cv::Mat(kf.image.size(), CV_8UC3, cv::Scalar(128, 128, 128)), "no confidence head")
                      : LabelledTile(ColorizeConfidence(kf.confidence), "confidence", ColorScale::kConfidence, 0,
                                     Percentile(kf.confidence, 0.98, false)));
  tiles.push_back(LabelledTile(ColorizeDepth(kf.depth_fit, lo, hi), "network fit", ColorScale::kDepth, lo, hi, "m"));
  cv::Mat final_masked = kf.depth_final.clone();
  if (!kf.confident.empty()) final_masked.setTo(0, kf.confident == 0);
  tiles.push_back(LabelledTile(ColorizeDepth(final_masked, lo, hi), "after GBA, confident", ColorScale::kDepth, lo, hi, "m"));
  if (!kf.ground_truth.empty()) {
    cv::Mat error = cv::abs(kf.depth_final - kf.ground_truth);
    error.setTo(0, kf.ground_truth <= 0);
    const double e_hi = std::max(0.05, Percentile(error, 0.98, true));
    tiles.push_back(LabelledTile(ColorizeDepth(error, 0, e_hi), "|error| after GBA", ColorScale::kDepth, 0, e_hi, "m"));
  }
  return MakeMontage(tiles, static_cast<int>(tiles.size()));
}

// Horizontal bars of seconds per stage.
cv::Mat TimingChart(const std::vector<std::pair<std::string, double>>& timings) {
  const int bar_h = 26, left = 210, width = 720;
  cv::Mat image(static_cast<int>(timings.size()) * bar_h + 50, width, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(image, "time per stage (s)", {10, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0}, 1, cv::LINE_AA);
  double most = 1e-9;
  for (const auto& t : timings) most = std::max(most, t.second);
  for (size_t i = 0; i < timings.size(); ++i) {
    const int y = 36 + static_cast<int>(i) * bar_h;
    const int w = static_cast<int>((width - left - 90) * timings[i].second / most);
    cv::putText(image, timings[i].first, {10, y + 17}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    cv::rectangle(image, cv::Rect(left, y + 3, std::max(w, 1), bar_h - 8), cv::Scalar(180, 110, 40), -1);
    std::ostringstream s;
    s.precision(3);
    s << timings[i].second;
    cv::putText(image, s.str(), {left + w + 6, y + 17}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
  }
  return image;
}

}  // namespace

void WriteReport(const std::string& dir, const ReportData& data) {
  std::string html =
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" + HtmlEscape(data.title) +
      "</title>\n<style>body{font-family:sans-serif;margin:24px;max-width:1500px}table{border-collapse:collapse;"
      "margin:8px 0 20px}td,th{border:1px solid #bbb;padding:4px 10px;text-align:right}th{background:#eee}"
      "td:first-child{text-align:left}img{max-width:100%;border:1px solid #ddd;margin:4px 0}</style></head><body>\n"
      "<h1>" + HtmlEscape(data.title) + "</h1>\n<ul>";
  for (const std::string& f : data.facts) html += "<li>" + HtmlEscape(f) + "</li>";
  html += "</ul>\n<h2>Depth per stage (keyframes against the ground-truth depth)</h2>\n" + HtmlTable(data.table_rows) +
          "<p>Sp: the map points' own depths at their pixels. Nearest / linear fill: the same points interpolated "
          "(the baselines). Network fit: the bases fitted to the map points (paper Eq. (4)–(6)). After LBA / GBA: "
          "the depth-weight optimization (paper §4). Confident: pixels whose confidence passes the threshold.</p>\n";
  for (const auto& [caption, rows] : data.tables) html += "<h2>" + HtmlEscape(caption) + "</h2>\n" + HtmlTable(rows);

  if (!data.strip.empty()) {
    std::vector<cv::Mat> rows;
    for (const ReportKeyframe& kf : data.strip) rows.push_back(StripRow(kf));
    cv::Mat strip;
    for (cv::Mat& r : rows) {
      if (r.cols != rows[0].cols) cv::resize(r, r, cv::Size(rows[0].cols, r.rows * rows[0].cols / r.cols));
    }
    cv::vconcat(rows, strip);
    WriteImage(dir + "/report_keyframes.png", strip);
    html += "<h2>Keyframes</h2>\n<img src=\"report_keyframes.png\" alt=\"keyframe strip\">\n";
  }
  if (!data.ground_truth_path.empty()) {
    Curve gt{"ground truth", {}, {}}, est{"estimate (aligned)", {}, {}};
    for (const Eigen::Vector3d& c : data.ground_truth_path) {
      gt.x.push_back(c.x());
      gt.y.push_back(c.y());
    }
    for (const Eigen::Vector3d& c : data.estimated_path) {
      est.x.push_back(c.x());
      est.y.push_back(c.y());
    }
    PlotOptions plot;
    plot.title = "trajectory, top view";
    plot.x_label = "x (m)";
    plot.y_label = "y (m)";
    WriteImage(dir + "/report_trajectory.png", PlotCurves({gt, est}, plot));
    html += "<h2>Trajectory</h2>\n<img src=\"report_trajectory.png\" alt=\"trajectory\">\n";
  }
  if (!data.errors.empty()) {
    std::vector<Curve> curves;
    double top = 0;
    for (const auto& [stage, e] : data.errors) {
      if (e.empty()) continue;
      std::vector<float> sorted = e;
      std::sort(sorted.begin(), sorted.end());
      top = std::max<double>(top, sorted[static_cast<size_t>(0.95 * (sorted.size() - 1))]);
    }
    top = std::max(top, 0.01);
    const int bins = 40;
    for (const auto& [stage, e] : data.errors) {
      if (e.empty()) continue;
      Curve c{stage, {}, {}};
      std::vector<double> count(bins, 0);
      for (float v : e) count[std::min(bins - 1, static_cast<int>(v / top * bins))] += 1;
      for (int b = 0; b < bins; ++b) {
        c.x.push_back((b + 0.5) * top / bins);
        c.y.push_back(count[b] / e.size());
      }
      curves.push_back(std::move(c));
    }
    PlotOptions plot;
    plot.title = "depth error per stage (last bin: everything beyond)";
    plot.x_label = "|depth − ground truth| (m)";
    plot.y_label = "share of pixels";
    WriteImage(dir + "/report_errors.png", PlotCurves(curves, plot));
    html += "<h2>Depth error</h2>\n<img src=\"report_errors.png\" alt=\"depth error histograms\">\n";
  }
  if (!data.mesh_picture.empty()) {
    WriteImage(dir + "/report_mesh.png", data.mesh_picture);
    html += "<h2>Mesh (TSDF fusion of the final depths; with a ground truth: beside it, from two corners)</h2>\n"
            "<img src=\"report_mesh.png\" alt=\"mesh\">\n";
  }
  if (!data.timings.empty()) {
    WriteImage(dir + "/report_timing.png", TimingChart(data.timings));
    html += "<h2>Timing</h2>\n<img src=\"report_timing.png\" alt=\"timing\">\n";
  }
  html += "</body></html>\n";
  WriteFileAtomic(dir + "/report.html", html);
}

}  // namespace bbc
