#pragma once

// Depth-completion metrics as the peers compute them (docs/design.md, "Metrics"): per image over pixels with
// ground truth > 1e-4 m (no cap), then averaged over images.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/json_io.h"

namespace bbc {

// Ground truth at or below this depth (metres) is "no depth": every metric, loss and
// coverage share counts the pixels above it only.
inline constexpr float kMinValidDepth = 1e-4f;

struct DepthMetrics {
  double rmse = 0;    // m
  double mae = 0;     // m
  double irmse = 0;   // 1/km
  double imae = 0;    // 1/km
  double rel = 0;     // mean |d| / gt
  double delta1 = 0;  // share of max(gt/pred, pred/gt) < 1.25
  double delta2 = 0;  // < 1.25²
  double delta3 = 0;  // < 1.25³
  double within10 = 0;  // share with |d| / gt < 10 %
  int64_t pixels = 0;   // valid pixels (per image) or images (an average)
};

// One image: pred and gt CV_32F metres; optional CV_8U mask (non-zero = use) restricts the
// pixels further (e.g. confidence above a threshold). Predictions ≤ 0 count with a tiny
// positive depth so inverse metrics stay finite.
DepthMetrics ComputeDepthMetrics(const cv::Mat& pred, const cv::Mat& gt, const cv::Mat& mask = cv::Mat());

// Mean over images (images without valid pixels are left out); `pixels` = image count.
DepthMetrics AverageMetrics(const std::vector<DepthMetrics>& per_image);

Json MetricsToJson(const DepthMetrics& m);

}  // namespace bbc
