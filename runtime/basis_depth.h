#pragma once

// The SLAM side's view of one network prediction (docs/design.md, "The SLAM maths" and
// "Export and runtime"): N depth bases and a confidence map at the input resolution; the
// dense depth is D(p) = Σᵢ wᵢ Bᵢ(p) with the weights w fitted to sparse depths (paper
// Eq. (4)–(6)). No LibTorch.

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <opencv2/core.hpp>
#include <vector>

#include "common/fit_rule.h"

namespace bbc {

// A sparse depth measurement at pixel (u, v) (pixel centres at integers), metres.
struct SparseDepthPoint {
  float u = 0, v = 0, depth = 0;
};

struct BasisDepth {
  // N maps, CV_32FC1, all of one size.
  std::vector<cv::Mat> bases;
  // CV_32FC1 ≥ 0 of the same size; empty when the model has no confidence head.
  cv::Mat confidence;

  int num_bases() const { return static_cast<int>(bases.size()); }
  cv::Size size() const { return bases.empty() ? cv::Size() : bases[0].size(); }
  bool has_confidence() const { return !confidence.empty(); }

  // Bilinear samples of all N bases at (u, v) into `values` (size N). False when (u, v) is
  // outside [0, W−1] × [0, H−1].
  bool Sample(double u, double v, double* values) const;
  // As Sample, and the derivatives of the bilinear interpolant w.r.t. u and v into `d_du`
  // and `d_dv` (each size N), as the SLAM Jacobians need them. Inside a pixel cell they are
  // exact; on a cell edge (integer u or v) they are those of the cell to the right / below,
  // except on the last column / row, where they are those of the cell to the left / above.
  bool SampleWithGradient(double u, double v, double* values, double* d_du, double* d_dv) const;
  // Bilinear confidence at (u, v); +inf without a confidence head, 0 outside the image.
  double SampleConfidence(double u, double v) const;

  // D = Σᵢ wᵢ Bᵢ (CV_32FC1). Throws bbc::Error when weights.size() ≠ N.
  cv::Mat Depth(const Eigen::VectorXd& weights) const;
  // CV_8UC1, 255 where confidence ≥ threshold (everywhere without a confidence head).
  cv::Mat ConfidenceMask(double threshold) const;
};

// The N bases of a BasisDepth interleaved per pixel (N floats per pixel, rows top to bottom),
// so that sampling all of them at one point reads four short runs of memory instead of 4·N
// scattered values: the SLAM factors' hot path (inline, so that it inlines there). A copy:
// later changes to the BasisDepth are not seen.
class InterleavedBases {
 public:
  explicit InterleavedBases(const BasisDepth& basis_depth);

  // The bilinear cell of a point, chosen as BasisDepth::SampleWithGradient chooses it: the N
  // values at its four corners, the point's offsets (ax, ay) in it, and whether the cell has
  // an extent along u / v (not in a one-pixel-wide / -high image).
  struct Cell {
    const float *p00, *p01, *p10, *p11;
    double ax, ay;
    bool extent_u, extent_v;
  };
  // False when (u, v) is outside [0, W−1] × [0, H−1].
  bool Locate(double u, double v, Cell* cell) const {
    const int w = size_.width, h = size_.height;
    if (!(u >= 0.0 && v >= 0.0 && u <= w - 1 && v <= h - 1) || num_bases_ == 0) return false;
    const int x0 = std::min(static_cast<int>(u), std::max(w - 2, 0));
    const int y0 = std::min(static_cast<int>(v), std::max(h - 2, 0));
    const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
    const size_t n = static_cast<size_t>(num_bases_);
    const float* base = data_.data();
    cell->p00 = base + (static_cast<size_t>(y0) * w + x0) * n;
    cell->p01 = base + (static_cast<size_t>(y0) * w + x1) * n;
    cell->p10 = base + (static_cast<size_t>(y1) * w + x0) * n;
    cell->p11 = base + (static_cast<size_t>(y1) * w + x1) * n;
    cell->ax = u - x0;
    cell->ay = v - y0;
    cell->extent_u = x1 > x0;
    cell->extent_v = y1 > y0;
    return true;
  }

  int num_bases() const { return num_bases_; }
  cv::Size size() const { return size_; }
  // The same values and derivatives as BasisDepth::SampleWithGradient, bit for bit.
  bool SampleWithGradient(double u, double v, double* values, double* d_du, double* d_dv) const;

 private:
  int num_bases_ = 0;
  cv::Size size_;
  std::vector<float> data_;
};

// The fit's rule (ridge, Huber IRLS, fallback, K < N; common/fit_rule.h): the training
// layer's, so that a model is fitted at run time as it was trained (take it from the model,
// ModelInfo::fit); and the runtime's own gate on the points' confidence.
struct WeightFitOptions : FitRule {
  WeightFitOptions() = default;
  WeightFitOptions(const FitRule& rule) : FitRule(rule) {}  // NOLINT: a rule is a complete set of options
  // Points whose confidence is below this are not used (0: all points).
  double min_confidence = 0.0;
};

struct WeightFit {
  Eigen::VectorXd weights;
  // Points used / dropped (outside the image, non-finite or non-positive depth, low confidence).
  int used = 0;
  int dropped = 0;
  // RMS of the depth residual over the used points, metres.
  double rms = 0.0;
};

// Fits the basis weights to sparse depths by the rule of common/fit_rule.h. Throws bbc::Error
// when no point is usable, or with underdetermined = "error" when fewer than N are.
WeightFit FitWeights(const BasisDepth& basis_depth, const std::vector<SparseDepthPoint>& points,
                     const WeightFitOptions& options = {});

// The points of a sparse depth map (CV_32FC1, 0 = none) as a list.
std::vector<SparseDepthPoint> SparsePointsFromMap(const cv::Mat& sparse);

}  // namespace bbc
