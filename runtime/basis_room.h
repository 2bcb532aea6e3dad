#pragma once

// What a set of bases leaves weight optimization (docs/design.md, "The bases' room"): the best
// any weights can do, and whether the bases are regional or spikes at the input points.

#include <opencv2/core/mat.hpp>

#include <Eigen/Core>
#include <vector>

#include "runtime/basis_depth.h"

namespace bbc {

// The weights minimizing Σ_p (Σᵢ wᵢ Bᵢ(p) − target(p))² over the pixels where `mask` (CV_8U)
// is set: the normal equations with a ridge of 1e-9 × the largest diagonal entry (for bases
// that coincide there). With the ground truth as the target, Depth(BestFitWeights(...)) bounds
// every weight optimization (the "best fit of the bases"). Zeros when no pixel is set.
Eigen::VectorXd BestFitWeights(const BasisDepth& bases, const cv::Mat& target, const cv::Mat& mask);

// The locality of each basis: the share of its high-frequency energy (the basis minus its
// Gaussian blur of `sigma_px`, squared) on the pixels of `near` (CV_8U, e.g. within 2 px of
// an input point) over the share of the image those pixels cover. 1: spread like the image;
// ≫ 1: spikes at the points, corrections no other view can use. NaN for a basis without
// high-frequency energy or an empty / full `near`.
std::vector<double> BasisLocality(const BasisDepth& bases, const cv::Mat& near, double sigma_px = 4.0);

}  // namespace bbc
