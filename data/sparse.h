#pragma once

// Sparse-depth protocols (docs/design.md, "Sparse protocols"): FAST corners with spatial spread, uniformly random
// valid pixels, or both; the paper's noise model; the disjoint input/fit split of balanced
// training. Everything is deterministic by seed.

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/options.h"

namespace bbc {

struct SparseOptions {
  // "fast", "random", "mixed" (FAST plus random pixels up to mixed_points) or, for training
  // only, "fast_or_random": each sample draws one of the two evaluated protocols (random with
  // probability random_share), so one network serves both rows of the table (docs/design.md,
  // "Sparse protocols in training"; not in the paper, which trains one network per protocol).
  std::string protocol = "fast";
  double random_share = 0.5;
  // Points of the network input per protocol.
  int fast_points = 125;
  int random_points = 500;
  int mixed_points = 500;
  // FAST intensity threshold; lowered (÷2, down to 5) when too few corners are found.
  int fast_threshold = 20;
  // Minimum distance between selected corners, pixels (halved when too few are left).
  double min_distance = 8.0;
  // Fewer usable points than this is an error (a blank image, a depth map without data).
  int min_points = 16;
  // The paper's noise: `noise_share` of the points get their depth scaled by
  // 1 ± U(noise_depth_min, noise_depth_max); every point's pixel moves by N(0, noise_pixel_sigma)
  // while keeping the depth of its true pixel.
  bool noise = false;
  double noise_share = 0.05;
  double noise_depth_min = 0.1;
  double noise_depth_max = 0.5;
  double noise_pixel_sigma = 2.0;
  // Balanced training: draw fit_points more points and split them off, disjoint from the
  // network's input, for the least-squares fit. Off: the fit uses the input points.
  bool split = false;
  int fit_points = 125;
  // With split: the fit set also holds the input points (input ∪ the disjoint fit points), so
  // the bases must fit well at the pixels the network was given too — where the fit takes
  // place at inference (docs/design.md, "Balanced training"; not in the paper).
  bool fit_includes_input = false;

  void Visit(OptionsVisitor& v);
  std::string Validate() const;
  // Points of the network input for the protocol.
  int InputPoints() const;
};

// A FAST corner: position (pixel centres at integers) and response.
struct Corner {
  float u = 0, v = 0, score = 0;
};

// FAST corners with non-maximum suppression, strongest first, at most max_corners.
std::vector<Corner> DetectFast(const cv::Mat& gray, int threshold, int max_corners);

struct SparsePoints {
  // Where each point is reported (after coordinate noise).
  std::vector<Eigen::Vector2f> uv;
  // Its depth in metres (of the true pixel; scaled for perturbed points).
  std::vector<float> depth;
  // The true pixel (x, y).
  std::vector<Eigen::Vector2i> pixel;
  // 1 where the depth was perturbed by the noise model.
  std::vector<uint8_t> perturbed;
  size_t size() const { return uv.size(); }
};

// Sparse depth map (CV_32F, 0 = none) with each point at round(uv); on a collision the
// first point wins.
cv::Mat RasterizeSparse(const SparsePoints& points, cv::Size size);

struct SparseSample {
  SparsePoints input;
  // Disjoint from `input` when options.split (plus the input points first with
  // fit_includes_input); otherwise equal to it.
  SparsePoints fit;
};

// Samples sparse depth from `depth` (CV_32F metres, 0 = missing) of `gray` (8-bit). With
// `corners` (a FAST cache's, already in this image's coordinates) no detection runs.
// Throws bbc::Error naming `source` when fewer than min_points usable points exist, or when
// the random protocol finds fewer valid pixels than it needs.
SparseSample SampleSparse(const cv::Mat& gray, const cv::Mat& depth, const SparseOptions& options,
                          uint64_t seed, const std::vector<Corner>* corners = nullptr,
                          const std::string& source = "frame");

}  // namespace bbc
