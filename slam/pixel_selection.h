#pragma once

// docs/design.md, "The SLAM maths", sample points for the relative factors: DSO-style gradient-based pixel
// selection, written from the description (DSO itself is GPL).
//
// The gradient magnitude image gets a threshold per block (median of the block's gradient
// magnitudes + threshold_offset, then averaged over the 3x3 neighbouring blocks). The image
// is split into cells of size c; each cell contributes the pixel whose gradient, projected
// onto a random direction of that cell, is largest among the pixels above the threshold. A
// cell with no such pixel retries on the 2x, 4x, ... coarser gradient (2x2 averages of the
// finer one) with the threshold times level_threshold_factor per level, and then takes the
// full-resolution pixel of the winning footprint with the largest projected gradient. The
// cell size is adapted (secant steps on log count over log c) until the count is near
// target_count; a count still above it is cut to target_count by a seeded random subset.

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "common/options.h"

namespace bbc {

struct PixelSelectionOptions {
  // Wanted number of pixels.
  int target_count = 1000;
  // Side of the blocks (pixels) of the adaptive gradient threshold.
  int block_size = 32;
  // Threshold = median gradient magnitude of the block + this (grey levels), smoothed over
  // 3x3 blocks. Gradients are central differences, (I(x+1) − I(x−1)) / 2.
  double threshold_offset = 7.0;
  // Levels tried per cell, full resolution included (1: no coarser fallback); the coarser
  // levels are used in flat cells, each with a lower threshold.
  int pyramid_levels = 3;
  // Threshold multiplier per coarser level.
  double level_threshold_factor = 0.75;
  // Pixels this close to the border (x < border or x >= width − border, same for y) are
  // never selected.
  int border = 4;
  // Pixels with confidence below this are never selected (only with a confidence image).
  double min_confidence = 0.0;
  // Seed of the random directions per cell and of the subset; the result is deterministic.
  uint64_t seed = 0;
  // Every field but the seed under its own name (configs/slam.yaml, slam.pixels).
  void Visit(OptionsVisitor& v);
  // Returns "" when valid, else e.g. "target_count = 0: must be > 0".
  std::string Validate() const;
};

// gray: CV_8UC1. confidence: empty or CV_32FC1 of the same size (a NaN confidence counts as
// below min_confidence). Returns pixel positions (x, y) at integer coordinates, unique,
// within the border, sorted by (y, x), at most target_count, and within ±20 % of it when the
// image has enough texture, spread over the image. Throws bbc::Error on an empty image, a
// wrong type, a confidence of another size or type, or invalid options.
std::vector<Eigen::Vector2i> SelectPixels(const cv::Mat& gray, const PixelSelectionOptions& options,
                                          const cv::Mat& confidence = cv::Mat());

}  // namespace bbc
