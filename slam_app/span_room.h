#pragma once

// How much room the bases leave multi-view optimization, and how much of it the relative
// depth factors can see (docs/design.md, "The bases' room"). Per keyframe the fit's error
// splits exactly into two orthogonal parts over the pixels with ground truth:
//   D_fit − D_gt = (D_fit − D_best) + (D_best − D_gt),
// D_best the least-squares fit of the bases to the ground truth: the first part lies in the
// bases' span (other weights could remove it), the second does not. Of the in-span part,
// the relative factors (paper Eq. (10)–(11)) see only what two overlapping views disagree on:
// at a surface point seen by keyframes i and j with in-span errors a and b, making the views
// agree can remove (a − b) / 2 from each, never the shared (a + b) / 2. The shared share is
// Σ((a + b)/2)² / Σ(((a + b)/2)² + ((a − b)/2)²) over the co-visible points of each keyframe
// with its previous `neighbours` keyframes (ground-truth poses and depth; a point counts when
// its depth in j agrees with j's ground truth within 2 %, i.e. not occluded).

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <deque>
#include <optional>

#include "common/camera.h"
#include "common/pose.h"

namespace bbc {

struct SpanRoomSummary {
  int keyframes = 0;
  // RMS over every keyframe's pixels with ground truth (pooled): the fit's error and its
  // in-span and out-of-span parts (fit² = in² + out²).
  double fit_rms = 0, in_span_rms = 0, out_of_span_rms = 0;
  // Pairs of co-visible keyframes compared, their co-visible points, and the share of the
  // in-span error energy at those points that both views share.
  int pairs = 0;
  int64_t covisible_points = 0;
  double shared_share = 0;
  // The mean share of a keyframe's sampled pixels seen by the compared neighbour.
  double covisible_share = 0;
};

class SpanRoom {
 public:
  // `camera` at the depth maps' size; every `stride`-th pixel and row is compared.
  explicit SpanRoom(const PinholeCamera& camera, int neighbours = 2, int stride = 2);

  // One keyframe: its fit and best-fit depths and ground truth (CV_32F, the camera's size; gt
  // ≤ 1e-4 = none) and its ground-truth pose (none: counted alone, no pairs).
  void Add(const cv::Mat& fit, const cv::Mat& best, const cv::Mat& gt, const std::optional<Pose>& T_cam_world_gt);

  SpanRoomSummary Summary() const;

 private:
  struct View {
    cv::Mat in_span, gt;
    Pose T_cam_world;
  };
  // Accumulates the pair (current → earlier).
  void Compare(const View& current, const View& earlier);

  PinholeCamera camera_;
  int neighbours_, stride_;
  std::deque<View> recent_;
  int keyframes_ = 0, pairs_ = 0;
  int64_t pixels_ = 0, covisible_ = 0, sampled_ = 0;
  double fit_sq_ = 0, in_sq_ = 0, out_sq_ = 0, shared_sq_ = 0, disagree_sq_ = 0;
};

}  // namespace bbc
