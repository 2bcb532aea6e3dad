#pragma once

// Internal to bbc_frontend (not installed): the state of Odometry (frontend/odometry.h) and
// the two-view geometry its parts share. The parts, one file each: the keyframe state machine
// (odometry.cc), PnP tracking (pnp_tracking.cc), map points from the sensor depth and by
// triangulation (triangulation.cc), the monocular two-view initialization (mono_init.cc) and
// the local bundle adjustment (local_ba.cc).

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <unordered_map>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "frontend/feature_tracker.h"
#include "frontend/odometry.h"

namespace bbc {
namespace frontend_internal {

inline constexpr double kPi = 3.14159265358979323846;

// The camera centre −Rᵀt of a T_cam_world pose.
Eigen::Vector3d Centre(const Pose& T_cam_world);

// The angle between two poses' rotations, degrees.
double RotationDeg(const Pose& a, const Pose& b);

// From a 3×3 rotation and a 3×1 translation (CV_64F), x_cam = R x_world + t.
Pose PoseFromRt(const cv::Mat& R_cv, const cv::Mat& tvec);

// From OpenCV's Rodrigues vector and translation, and back.
Pose PoseFromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec);

void PoseToRvecTvec(const Pose& T, cv::Mat* rvec, cv::Mat* tvec);

// K as a CV_64F matrix.
cv::Mat CameraMatrix(const PinholeCamera& camera);

// Angle between the rays of two pixels, each in its own camera's frame (rotation ignored:
// what the initialization's parallax test needs before any pose is known), degrees.
double RayAngleDeg(const Eigen::Matrix3d& K_inv, const Eigen::Vector2d& a, const Eigen::Vector2d& b);

// The upper median (0 for none).
double Median(std::vector<double> v);

// Linear (DLT) triangulation from two views with T_cam_world poses, in world coordinates;
// nullopt when the homogeneous solution is at infinity.
std::optional<Eigen::Vector3d> Triangulate(const PinholeCamera& camera, const Pose& T1, const Eigen::Vector2d& uv1,
                                           const Pose& T2, const Eigen::Vector2d& uv2);

}  // namespace frontend_internal

struct Odometry::Impl {
  FrontendOptions options;
  FrontendMode mode;
  PinholeCamera camera;
  FeatureTracker tracker;
  std::vector<FrontendPoint> points;
  std::vector<int64_t> keyframes;
  // Each keyframe's segment and current pose (refined by the local BA).
  std::vector<int> keyframe_segments;
  std::unordered_map<int64_t, Pose> keyframe_poses;
  // The frame at which the current (re)initialization began.
  int64_t init_start = 0;
  // mono: the initialization's reference frame (its tracks' pixels and its pose: the origin,
  // or after lost tracking the predicted pose).
  bool has_reference = false;
  int64_t reference_frame = 0;
  Pose reference_pose;
  std::unordered_map<int64_t, Eigen::Vector2d> reference_uv;
  std::vector<cv::Mat> reference_pyramid;  // its KLT pyramid (FeatureTracker::Realign)
  int lost = 0;
  int segment = 0;
  int64_t frames = 0;
  // Whether a frame had enough corners to start on (the frames before it are skipped), and
  // the most usable corners seen before.
  bool initialized = false;
  int best_usable = 0;
  // Track id → index into `points` (points of the current segment only).
  std::unordered_map<int64_t, int> point_of_track;
  // gt-pose: a track's first keyframe observation, the start of its triangulation baseline.
  struct FirstObservation {
    int64_t frame = 0;
    Eigen::Vector2d uv;
  };
  std::unordered_map<int64_t, FirstObservation> first_observation;
  // The last two poses, for the constant-velocity prediction.
  std::vector<Pose> recent;
  // rgbd with dense_fallback: the previous frame (dense_tracking.cc), and the frames whose
  // pose came from the dense alignment.
  cv::Mat previous_gray, previous_depth;
  Pose previous_pose;
  bool has_previous = false;
  int dense_tracked = 0;
  // The last keyframe: pose, frame and how many map points it tracked.
  Pose keyframe_pose;
  int64_t keyframe_frame = 0;
  int keyframe_tracked = 0;
  // The last keyframe's KLT pyramid and its tracks' pixels there (FeatureTracker::Realign).
  std::vector<cv::Mat> keyframe_pyramid;
  std::unordered_map<int64_t, Eigen::Vector2d> keyframe_uv;
  // Keyframe `index`, its map work done, becomes the last keyframe above.
  void BecomeLastKeyframe(int64_t index);

  Impl(const FrontendOptions& o, const PinholeCamera& c) : options(o), mode(o.Mode()), camera(c), tracker(o.tracker) {}

  bool Rgbd() const { return mode == FrontendMode::kRgbd; }
  bool Mono() const { return mode == FrontendMode::kMono; }
  // The modes whose poses come from PnP on the map points.
  bool Tracks() const { return mode != FrontendMode::kGtPose; }

  // The constant-velocity prediction of the next pose.
  Pose Predict() const;
  // Throws bbc::Error naming the frame for a missing input or one of the wrong size or type.
  void CheckInputs(int64_t index, const cv::Mat& gray, const cv::Mat& depth, const std::optional<Pose>& gt) const;
  // Drops the bookkeeping of tracks the tracker no longer has.
  void ForgetDeadTracks();
  // The tracks that have a map point.
  int TrackedPoints() const;
  // PnP + RANSAC on the tracks with map points; false when lost. Removes outlier tracks.
  bool SolvePose(const Pose& prediction, Pose* T_cam_world, int* inliers_out);
  // rgbd: this frame aligned densely to the previous one from `prediction`; false when the
  // alignment fails or lands far from the prediction (dense_tracking.cc).
  bool DenseAlign(const cv::Mat& gray, const cv::Mat& depth, const Pose& prediction, Pose* T_cam_world) const;
  void RememberFrame(const cv::Mat& gray, const cv::Mat& depth, const Pose& T_cam_world);
  // gt-pose: drops the tracks whose point reprojects farther than ransac_px from them (a
  // track that slid off its point); returns how many tracks with points remain.
  int DropOutlierTracks(const Pose& T_cam_world);
  // The keyframe rules of frontend/odometry.h.
  bool IsKeyframe(int64_t index, const Pose& T_cam_world, int tracked) const;
  // rgbd: a point from the sensor depth at every track without one (off depth edges).
  void CreateDepthPoints(int64_t index, const Pose& T_cam_world, const cv::Mat& depth);
  // gt-pose: two-view points for the tracks whose baseline to their first keyframe
  // observation has enough parallax.
  void TriangulatePoints(int64_t index, const Pose& T_cam_world);
  // Adds a keyframe to the map (its segment and pose).
  void AddMapKeyframe(int64_t index, const Pose& T_cam_world);
  // The keyframe work: observations of tracked points, new corners, new points, local BA.
  void MakeKeyframe(int64_t index, const Pose& T_cam_world, const cv::Mat& depth);
  // The local bundle adjustment of the file comment, after a keyframe was added.
  void LocalBundleAdjust(size_t held = 2);
  // mono: the two-view bundle adjustment of a new initialization (its reference held),
  // the map then rescaled so that the points' median depth in the reference is
  // mono_scene_depth (frontend/local_ba.cc).
  void RefineInitialization();
  // Textureless start: none of the first max_init_frames frames of the sequence had
  // min_inliers usable corners.
  void CheckInitFrames(int64_t index, int usable);
  // mono: this frame becomes the initialization's reference (with enough corners).
  void StartReference(int64_t index, const Pose& pose);
  // mono: the two-view initialization of the file comment; true when the map starts here.
  bool InitializeMono(int64_t index);
};

}  // namespace bbc
