#pragma once

// report.html of `bbc slam` (docs/design.md, "SLAM integration"): the metrics table, a
// keyframe strip, the trajectory against the ground truth, depth-error histograms per stage,
// a shaded picture of the mesh and the timing chart, each a PNG beside the page.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "common/json_io.h"
#include "runtime/basis_depth.h"

namespace bbc {

struct ReportKeyframe {
  int64_t index = 0;
  // BGR at the network's size, with the map points drawn by the report.
  cv::Mat image;
  std::vector<SparseDepthPoint> points;
  // CV_32F; empty without a confidence head.
  cv::Mat confidence;
  // CV_32F metres: the network fit and after GBA (unmasked), the ground truth (may be empty).
  cv::Mat depth_fit, depth_final, ground_truth;
  // CV_8U, 255 where the confidence passes the threshold.
  cv::Mat confident;
};

struct ReportData {
  std::string title;
  // Lines shown under the title (sequence, model, mode, …).
  std::vector<std::string> facts;
  // The metrics table as HTML rows are made from `table_rows` (first row = header).
  std::vector<std::vector<std::string>> table_rows;
  // Further tables (trajectory, mesh, timing), each with a caption.
  std::vector<std::pair<std::string, std::vector<std::vector<std::string>>>> tables;
  std::vector<ReportKeyframe> strip;
  // Camera centres, ground truth and the aligned estimate (empty without ground truth).
  std::vector<Eigen::Vector3d> ground_truth_path, estimated_path;
  // Absolute depth errors (metres) per stage, for the histograms.
  std::vector<std::pair<std::string, std::vector<float>>> errors;
  cv::Mat mesh_picture;
  // Seconds per stage.
  std::vector<std::pair<std::string, double>> timings;
};

// Writes `dir`/report.html and its pictures (report_*.png). Throws bbc::Error naming a file
// that cannot be written.
void WriteReport(const std::string& dir, const ReportData& data);

// An HTML-escaped copy of `text`.
std::string HtmlEscape(const std::string& text);

}  // namespace bbc
