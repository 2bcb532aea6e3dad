#pragma once

// The bundled visual odometry of `bbc slam` (docs/design.md, "SLAM integration"): a small,
// real front end in the spirit of ORB-SLAM3's RGB-D tracking (reference only, GPL; written
// from the description). No LibTorch. In every mode the tracks are followed frame to frame
// (FeatureTracker) and then re-tracked in one step from the last keyframe's image
// (realign_px), so that a track's pixel does not drift between keyframes.
//
//   rgbd     map points are created at keyframes from the sensor depth at the tracks
//            (metric scale); every frame's pose comes from PnP + RANSAC on the tracks that
//            have map points, refined by Levenberg–Marquardt on the inliers.
//   gt-pose  poses are the ground truth; map points are triangulated (linear, two views)
//            from a track's first keyframe observation and a later keyframe once the
//            parallax is at least min_parallax_deg, and kept when in front of both cameras
//            with a reprojection error below ransac_px in both. A track whose point later
//            reprojects farther than ransac_px from it is dropped (the PnP outliers of rgbd).
//   mono     two-view initialization: a reference frame with min_inliers corners, then the
//            first frame whose tracks from it have a median parallax of
//            mono_init_parallax_deg. Each candidate frame's tracks are first re-tracked in
//            one step from the reference image (FeatureTracker::Realign: the frame-to-frame
//            chain drifts by ~1 px over the init window, which let the essential matrix
//            confuse rotation and translation). Then essential matrix (RANSAC, ransac_px), recoverPose,
//            triangulation of the inliers (cheirality, reprojection, parallax of
//            min_parallax_deg / 2 each), a median parallax of the triangulated points of
//            mono_init_parallax_deg, and at least min_inliers points. The map's scale is free: it is set so that the initial
//            points' median depth in the reference is mono_scene_depth, after a two-view
//            bundle adjustment (reference held; Odometry::Impl::RefineInitialization) that
//            the later local BAs, which hold their two oldest keyframes, cannot do. The reference frame
//            is the map's first keyframe (its pose the world's origin), though its
//            FrameResult came before tracking started; the frames between it and the
//            initialization have no pose. Then PnP tracking as rgbd, and new points
//            triangulated at keyframes as gt-pose, with the estimated poses.
//
// Local bundle adjustment (mono, with local_ba_window > 0): at every keyframe the poses of
// the last local_ba_window keyframes of the segment and the points they observe (with two or
// more keyframe observations) by Ceres (reprojection, Huber at ransac_px); the two oldest
// keyframes of the window are held constant (the gauge and the scale), as are the poses of
// older keyframes that observe the points. Not in rgbd: a reprojection-only BA gives up the
// sensor's metric scale (measured on the test clip of frontend/odometry_test.cc:
// docs/design.md, "SLAM integration"). Observations that stay farther than 2 × ransac_px
// from their point afterwards, or whose point left [min_depth, max_depth], are removed (a
// point without the newest keyframe's observation no longer tracks). KeyframePose() gives a
// keyframe's refined pose: the FrameResult of a keyframe is its pose after its own local BA,
// later ones move it.
//
// Keyframes: the first frame, then a frame whose tracked map points fall below
// keyframe_tracked_ratio of those of the last keyframe, or that moved keyframe_translation
// / keyframe_rotation_deg from it, or keyframe_max_gap frames after it. At a keyframe the
// tracker is topped up with new corners.
//
// Lost tracking (rgbd and mono: fewer than min_inliers PnP inliers; every mode: fewer than
// min_inliers tracks): the frame keeps the constant-velocity prediction of its pose (gt-pose
// keeps the ground truth), is marked lost, the tracks are cleared and a new map segment
// starts: at this frame, made a keyframe (rgbd, gt-pose), or (mono) with a new two-view
// initialization whose reference is this frame at its predicted pose (the frames until it
// succeeds have no pose; a new monocular segment has its own scale). Points of earlier
// segments keep their indices and are not observed again.
// Sensor depth serves only to create rgbd map points; it never reaches the network.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/camera.h"
#include "common/options.h"
#include "common/pose.h"
#include "frontend/feature_tracker.h"

namespace bbc {

// The front end's modes (see the file comment); FrontendModeName gives the name slam.frontend.mode
// and metrics.json use: "rgbd", "gt-pose", "mono".
enum class FrontendMode { kRgbd, kGtPose, kMono };
const char* FrontendModeName(FrontendMode mode);

struct FrontendOptions {
  // A FrontendModeName (see the file comment); Mode() is the enum.
  std::string mode = "rgbd";
  TrackerOptions tracker;
  // Fewer PnP inliers (rgbd) or tracks than this: lost. At least 6 (RANSAC's minimal
  // sets take 5 points).
  int min_inliers = 20;
  // Tracking starts at the first frame with min_inliers usable corners (corners with depth in
  // rgbd); the frames before it are skipped (FrameResult::initialized false). No such frame
  // among the first max_init_frames is an error (a textureless sequence).
  int max_init_frames = 30;
  // rgbd: a frame whose feature tracking fails (too few tracks or PnP inliers) is aligned
  // densely to the previous frame (Open3D's RGB-D odometry, photometric + depth) instead of
  // taking the constant-velocity prediction; only when that fails too is tracking lost.
  bool dense_fallback = true;
  // RANSAC reprojection threshold, pixels.
  double ransac_px = 2.0;
  // Keyframe rules (see the file comment).
  double keyframe_translation = 0.08;
  double keyframe_rotation_deg = 8.0;
  double keyframe_tracked_ratio = 0.6;
  int keyframe_max_gap = 10;
  // Sensor depths (rgbd) and triangulated depths outside [min_depth, max_depth] make no point.
  double min_depth = 0.1;
  double max_depth = 10.0;
  // rgbd: a track whose 3×3 sensor depth has a hole or spans more than this ratio (max/min)
  // sits on a depth edge and makes no point (0: no test).
  double depth_edge_ratio = 1.05;
  // gt-pose and mono: least parallax between the two rays of a triangulation.
  double min_parallax_deg = 3.0;
  // Every frame's tracks are re-tracked in one KLT step from the last keyframe's image
  // (and, in mono's initialization, from the reference's), moving each at most this many
  // pixels from its frame-to-frame position (FeatureTracker::Realign; 0 = off). The chain
  // alone drifts by a random walk (~1 px over 30 frames on the unseen world's rooms), which
  // the PnP poses and the triangulations inherit (measured: docs/design.md, "SLAM integration").
  double realign_px = 3.0;
  // mono: the initialization's least median parallax (of the triangulated points, rotation
  // removed). With a small baseline the rotation and the translation are confused and the
  // map's depths do not match its translations (bas-relief); with the re-tracking above, 6°
  // gave a smaller per-keyframe scale spread than 8° (the 200-frame test clip: 1.3 against
  // 2.2 %) and depths that match the translations on the measured sequences (docs/design.md,
  // "SLAM integration").
  double mono_init_parallax_deg = 6.0;
  // mono: the initial map's median depth (the scale of a monocular map is arbitrary; this
  // keeps the network's sparse input in the depth range it was trained on).
  double mono_scene_depth = 2.5;
  // mono: local bundle adjustment window, keyframes (0 = off), and its iterations.
  int local_ba_window = 5;
  int local_ba_iterations = 10;
  void Visit(OptionsVisitor& v);
  // "" when valid, else "<key> = value: must be …" (tracker.<key> for the tracker's; keys
  // bare, the holder adds the section: common/options.h).
  std::string Validate() const;
  // The mode as the enum; throws bbc::Error naming slam.frontend.mode when it is none.
  FrontendMode Mode() const;
};

// The sensor depth at `uv` (CV_32F metres) as the rgbd front end uses it for a map point:
// that of the nearest pixel, 0 unless inside [min_depth, max_depth] and off depth edges
// (depth_edge_ratio). `bilinear`: off an edge, interpolated at the sub-pixel position instead
// (a grazing floor changes depth by centimetres a pixel): the SLAM session's depth of each
// view of a map point for GBA's sensor depth factors (docs/design.md "SLAM integration").
double UsableSensorDepth(const cv::Mat& depth, const Eigen::Vector2d& uv, const FrontendOptions& options, bool bilinear = false);

struct FrontendPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // (keyframe frame index, observed pixel), one per keyframe that observed the point.
  std::vector<std::pair<int64_t, Eigen::Vector2d>> observations;
  // Map segment (0, then +1 after every lost tracking).
  int segment = 0;
};

struct FrameResult {
  int64_t index = 0;
  double timestamp = 0.0;
  Pose T_cam_world;
  bool keyframe = false;
  // This frame lost tracking (its pose is the constant-velocity prediction).
  bool lost = false;
  // rgbd: feature tracking failed and the dense alignment gave the pose (not lost).
  bool dense = false;
  // False for the frames before tracking started (they have no pose), and in mono for the
  // frames of a re-initialization after lost tracking.
  bool initialized = true;
  // Tracks after KLT, and PnP inliers (rgbd; the tracks with map points in gt-pose).
  int tracks = 0;
  int inliers = 0;
};

class Odometry {
 public:
  // Throws bbc::Error with "FrontendOptions: " and Validate()'s message, or for a camera of
  // zero size.
  Odometry(const FrontendOptions& options, const PinholeCamera& camera);
  ~Odometry();
  Odometry(const Odometry&) = delete;
  Odometry& operator=(const Odometry&) = delete;

  // Processes the next frame: gray CV_8UC1 of the camera's size; depth CV_32F metres (0 =
  // none) of the same size in rgbd (ignored otherwise); the ground-truth T_cam_world in
  // gt-pose. Frame indices count the calls from 0. Throws bbc::Error naming the frame when
  // an input is missing or has the wrong size or type, and when none of the first
  // max_init_frames frames has min_inliers corners with usable depth (rgbd) or corners
  // (gt-pose): a textureless sequence cannot be tracked.
  FrameResult Process(const cv::Mat& gray, const cv::Mat& depth, const std::optional<Pose>& gt_T_cam_world,
                      double timestamp);

  // Every map point so far; indices are stable (points are never removed or reordered).
  const std::vector<FrontendPoint>& points() const;
  // Frame indices of the keyframes, in order (in mono the first is the initialization's
  // reference frame).
  const std::vector<int64_t>& keyframes() const;
  // A keyframe's current pose (after the local bundle adjustments so far); throws
  // bbc::Error for a frame that is not a keyframe.
  Pose KeyframePose(int64_t frame) const;
  // Times tracking was lost, and map segments (1 + lost).
  int lost_count() const;
  // rgbd: frames whose feature tracking failed and whose pose the dense alignment gave.
  int dense_tracked_count() const;
  int segments() const;
  const FrontendOptions& options() const;

 private:
  // Tracker, map points, keyframes, track → point table, recent poses (in the .cc file).
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bbc
