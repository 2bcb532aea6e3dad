#pragma once

// The front end's feature tracks (docs/design.md, "SLAM integration"): FAST corners kept
// apart by a minimum-distance mask, tracked frame to frame by pyramidal Lucas–Kanade with a
// forward–backward check. Written from the method's description (VINS-Mono's feature tracker
// is GPL and was not used). No LibTorch.

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/options.h"

namespace bbc {

struct TrackerOptions {
  // Most tracks kept at once; Detect() tops the tracks up to this.
  int max_features = 300;
  // New corners keep at least this distance (pixels) from every track and from each other.
  double min_distance = 8.0;
  // FAST threshold (grey levels); lowered (÷2, down to 5) when too few corners are found.
  int fast_threshold = 8;
  // Pyramidal KLT: window side (pixels, odd) and pyramid levels above the full image.
  int klt_window = 21;
  int klt_levels = 3;
  // A track survives when tracking it back lands within this many pixels of where it started.
  double max_forward_backward_px = 1.0;
  // Corners and tracks closer than this to the border are dropped.
  int border = 8;
  void Visit(OptionsVisitor& v);
  // "" when valid, else "<key> = value: must be …" (keys bare: FrontendOptions holds it as
  // its "tracker" section and adds that, common/options.h).
  std::string Validate() const;
};

struct Track {
  // Unique over the tracker's life, increasing with creation.
  int64_t id = 0;
  // Position in the current image (pixel centres at integers).
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  // Frames this track has been followed (1 in the frame that created it).
  int age = 1;
};

class FeatureTracker {
 public:
  // Throws bbc::Error with "TrackerOptions: " and Validate()'s message.
  explicit FeatureTracker(const TrackerOptions& options);

  // Follows every track into `gray` (CV_8UC1, the size of the first image); tracks that fail
  // KLT or the forward–backward check, or leave the border, are removed. The first call only
  // stores the image. Returns the number of tracks that survived. Throws bbc::Error on an
  // empty image, a wrong type or a size change.
  int Track(const cv::Mat& gray);
  // Adds FAST corners of the current image (strongest first) at least min_distance from
  // every track until there are max_features tracks; returns how many were added.
  int Detect();
  // Re-tracks every track that has a position in `reference_uv` from that reference image
  // (its pyramid(), kept by the caller) straight into the current image, starting at its
  // chained position: frame-to-frame chaining drifts by a random walk, one step does not.
  // A track moves when that step and its way back both converge, the way back lands within
  // max_forward_backward_px of the reference position, the move is at most max_shift_px and
  // it stays off the border; returns how many moved. The front end calls it every frame with
  // the last keyframe's image and, in mono's initialization, with the reference's
  // (frontend/odometry.h, realign_px).
  int Realign(const std::vector<cv::Mat>& reference_pyramid,
              const std::unordered_map<int64_t, Eigen::Vector2d>& reference_uv, double max_shift_px);
  // The current image's KLT pyramid (empty before the first image). Track() builds a new
  // one for every image, so a copy kept by the caller stays that image's.
  const std::vector<cv::Mat>& pyramid() const { return previous_pyramid_; }
  // Removes the tracks with these ids (e.g. RANSAC outliers).
  void Remove(const std::vector<int64_t>& ids);
  // Removes every track (a reset after lost tracking).
  void Clear();
  const std::vector<bbc::Track>& tracks() const { return tracks_; }

 private:
  TrackerOptions options_;
  cv::Mat previous_;
  std::vector<cv::Mat> previous_pyramid_;
  std::vector<bbc::Track> tracks_;
  int64_t next_id_ = 0;
};

}  // namespace bbc
