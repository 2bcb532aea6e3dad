#include "frontend/odometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <sstream>
#include <limits>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <unordered_map>
#include <unordered_set>

#include <ceres/ceres.h>

#include "common/check.h"
#include "slam/point_factors.h"
#include "slam/pose_manifold.h"

namespace bbc {

void FrontendOptions::Visit(OptionsVisitor& v) {
  v.Field("mode", mode);
  v.Section("tracker", tracker);
  v.Field("min_inliers", min_inliers);
  v.Field("max_init_frames", max_init_frames);
  v.Field("ransac_px", ransac_px);
  v.Field("keyframe_translation", keyframe_translation);
  v.Field("keyframe_rotation_deg", keyframe_rotation_deg);
  v.Field("keyframe_tracked_ratio", keyframe_tracked_ratio);
  v.Field("keyframe_max_gap", keyframe_max_gap);
  v.Field("min_depth", min_depth);
  v.Field("depth_edge_ratio", depth_edge_ratio);
  v.Field("max_depth", max_depth);
  v.Field("min_parallax_deg", min_parallax_deg);
  v.Field("mono_init_parallax_deg", mono_init_parallax_deg);
  v.Field("mono_scene_depth", mono_scene_depth);
  v.Field("local_ba_window", local_ba_window);
  v.Field("local_ba_iterations", local_ba_iterations);
}

std::string FrontendOptions::Validate() const {
  return Validator("slam.frontend")
      .OneOf("mode", mode, {"rgbd", "gt-pose", "mono"})
      .AtLeast("min_inliers", min_inliers, 6)
      .AtLeast("max_init_frames", max_init_frames, 1)
      .Positive("ransac_px", ransac_px)
      .Positive("keyframe_translation", keyframe_translation)
      .Positive("keyframe_rotation_deg", keyframe_rotation_deg)
      .InRange("keyframe_tracked_ratio", keyframe_tracked_ratio, 0.0, 1.0)
      .Positive("keyframe_max_gap", keyframe_max_gap)
      .Positive("min_depth", min_depth)
      .Require(depth_edge_ratio == 0 || depth_edge_ratio >= 1, "depth_edge_ratio", depth_edge_ratio, "must be 0 or >= 1")
      .Require(max_depth > min_depth, "max_depth", max_depth, "must be > slam.frontend.min_depth")
      .InRange("min_parallax_deg", min_parallax_deg, 0.0, 90.0)
      .InRange("mono_init_parallax_deg", mono_init_parallax_deg, 0.0, 90.0)
      .Positive("mono_scene_depth", mono_scene_depth)
      .AtLeast("local_ba_window", local_ba_window, 0)
      .Positive("local_ba_iterations", local_ba_iterations)
      .Merge(tracker.Validate())
      .message();
}

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d Centre(const Pose& T_cam_world) { return -(T_cam_world.R().transpose() * T_cam_world.translation()); }

double RotationDeg(const Pose& a, const Pose& b) { return a.rotation().angularDistance(b.rotation()) * 180.0 / kPi; }

// From a 3×3 rotation and a 3×1 translation (CV_64F), x_cam = R x_world + t.
Pose PoseFromRt(const cv::Mat& R_cv, const cv::Mat& tvec) {
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = R_cv.at<double>(r, c);
  }
  return Pose(Eigen::Quaterniond(R), Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
}

Pose PoseFromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  return PoseFromRt(R_cv, tvec);
}

void PoseToRvecTvec(const Pose& T, cv::Mat* rvec, cv::Mat* tvec) {
  const Eigen::Matrix3d R = T.R();
  cv::Mat R_cv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R_cv.at<double>(r, c) = R(r, c);
  }
  cv::Rodrigues(R_cv, *rvec);
  *tvec = (cv::Mat_<double>(3, 1) << T.translation().x(), T.translation().y(), T.translation().z());
}

cv::Mat CameraMatrix(const PinholeCamera& camera) {
  cv::Mat K(3, 3, CV_64F);
  const Eigen::Matrix3d K_e = camera.K();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = K_e(r, c);
  }
  return K;
}

// Angle between the rays of two pixels, each in its own camera's frame (rotation ignored:
// what the initialization's parallax test needs before any pose is known), degrees.
double RayAngleDeg(const Eigen::Matrix3d& K_inv, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double c = (K_inv * a.homogeneous()).normalized().dot((K_inv * b.homogeneous()).normalized());
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / kPi;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Linear (DLT) triangulation from two views with T_cam_world poses, in world coordinates;
// nullopt when the homogeneous solution is at infinity.
std::optional<Eigen::Vector3d> Triangulate(const PinholeCamera& camera, const Pose& T1, const Eigen::Vector2d& uv1,
                                           const Pose& T2, const Eigen::Vector2d& uv2) {
  Eigen::Matrix<double, 3, 4> P1, P2;
  P1 << T1.R(), T1.translation();
  P2 << T2.R(), T2.translation();
  P1 = camera.K() * P1;
  P2 = camera.K() * P2;
  Eigen::Matrix4d A;
  A.row(0) = uv1.x() * P1.row(2) - P1.row(0);
  A.row(1) = uv1.y() * P1.row(2) - P1.row(1);
  A.row(2) = uv2.x() * P2.row(2) - P2.row(0);
  A.row(3) = uv2.y() * P2.row(2) - P2.row(1);
  // Rows scaled to unit norm: the conditioning then does not depend on the pixel scale.
  for (int r = 0; r < 4; ++r) A.row(r).normalize();
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X(3)) < 1e-12) return std::nullopt;
  const Eigen::Vector3d point = X.head<3>() / X(3);
  if (!point.allFinite()) return std::nullopt;
  return point;
}

}  // namespace

struct Odometry::Impl {
  FrontendOptions options;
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
  // The last keyframe: pose, frame and how many map points it tracked.
  Pose keyframe_pose;
  int64_t keyframe_frame = 0;
  int keyframe_tracked = 0;

  Impl(const FrontendOptions& o, const PinholeCamera& c) : options(o), camera(c), tracker(o.tracker) {}

  bool Rgbd() const { return options.mode == "rgbd"; }
  bool Mono() const { return options.mode == "mono"; }
  // The modes whose poses come from PnP on the map points.
  bool Tracks() const { return options.mode != "gt-pose"; }

  Pose Predict() const {
    if (recent.empty()) return Pose::Identity();
    if (recent.size() < 2) return recent.back();
    // T_c2_w = (T_c1_w T_c0_w⁻¹) T_c1_w.
    const Pose& a = recent[recent.size() - 2];
    const Pose& b = recent.back();
    return (b * a.Inverse()) * b;
  }

  void CheckInputs(int64_t index, const cv::Mat& gray, const cv::Mat& depth, const std::optional<Pose>& gt) const {
    const auto size_text = [](const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); };
    const std::string camera_size = std::to_string(camera.width()) + "x" + std::to_string(camera.height());
    if (gray.empty()) BBC_THROW() << "frame " << index << ": image missing";
    if (gray.type() != CV_8UC1) {
      BBC_THROW() << "frame " << index << ": image is " << cv::typeToString(gray.type())
                  << ", the front end needs 8-bit grey (CV_8UC1)";
    }
    if (gray.cols != camera.width() || gray.rows != camera.height()) {
      BBC_THROW() << "frame " << index << ": image is " << size_text(gray) << ", the camera " << camera_size;
    }
    if (Rgbd()) {
      if (depth.empty()) BBC_THROW() << "frame " << index << ": depth missing (rgbd mode needs a depth image)";
      if (depth.type() != CV_32FC1) {
        BBC_THROW() << "frame " << index << ": depth is " << cv::typeToString(depth.type())
                    << ", rgbd mode needs CV_32F metres";
      }
      if (depth.cols != camera.width() || depth.rows != camera.height()) {
        BBC_THROW() << "frame " << index << ": depth is " << size_text(depth) << ", the camera " << camera_size;
      }
    } else if (!Tracks() && !gt.has_value()) {
      BBC_THROW() << "frame " << index << ": ground-truth pose missing (gt-pose mode needs one)";
    }
  }

  // Drops the bookkeeping of tracks the tracker no longer has.
  void ForgetDeadTracks() {
    std::unordered_set<int64_t> live;
    for (const Track& t : tracker.tracks()) live.insert(t.id);
    for (auto it = point_of_track.begin(); it != point_of_track.end();) {
      it = live.count(it->first) ? std::next(it) : point_of_track.erase(it);
    }
    for (auto it = first_observation.begin(); it != first_observation.end();) {
      it = live.count(it->first) ? std::next(it) : first_observation.erase(it);
    }
  }

  int TrackedPoints() const {
    int n = 0;
    for (const Track& t : tracker.tracks()) n += point_of_track.count(t.id) > 0;
    return n;
  }

  // PnP + RANSAC on the tracks with map points; false when lost. Removes outlier tracks.
  bool SolvePose(const Pose& prediction, Pose* T_cam_world, int* inliers_out) {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    std::vector<int64_t> ids;
    for (const Track& t : tracker.tracks()) {
      const auto it = point_of_track.find(t.id);
      if (it == point_of_track.end()) continue;
      const Eigen::Vector3d& p = points[it->second].position;
      object.emplace_back(p.x(), p.y(), p.z());
      image.emplace_back(t.uv.x(), t.uv.y());
      ids.push_back(t.id);
    }
    *inliers_out = 0;
    if (static_cast<int>(object.size()) < options.min_inliers) return false;
    const cv::Mat K = CameraMatrix(camera);
    cv::Mat rvec, tvec;
    PoseToRvecTvec(prediction, &rvec, &tvec);
    std::vector<int> inliers;
    const bool ok = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, /*useExtrinsicGuess=*/true,
                                       /*iterationsCount=*/100, static_cast<float>(options.ransac_px),
                                       /*confidence=*/0.999, inliers, cv::SOLVEPNP_ITERATIVE);
    if (!ok || static_cast<int>(inliers.size()) < options.min_inliers) return false;
    // Levenberg–Marquardt on the RANSAC inliers, then once more on the inliers of the
    // refined pose (tracks that slid by more than ransac_px drop out).
    std::vector<bool> is_inlier(object.size(), false);
    for (int i : inliers) is_inlier[i] = true;
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<cv::Point3d> object_in;
      std::vector<cv::Point2d> image_in;
      for (size_t i = 0; i < object.size(); ++i) {
        if (!is_inlier[i]) continue;
        object_in.push_back(object[i]);
        image_in.push_back(image[i]);
      }
      if (static_cast<int>(object_in.size()) < options.min_inliers) return false;
      cv::solvePnPRefineLM(object_in, image_in, K, cv::noArray(), rvec, tvec);
      if (!cv::checkRange(rvec) || !cv::checkRange(tvec)) return false;
      if (pass == 1) break;
      std::vector<cv::Point2d> projected;
      cv::projectPoints(object, rvec, tvec, K, cv::noArray(), projected);
      for (size_t i = 0; i < object.size(); ++i) {
        const cv::Point2d d = projected[i] - image[i];
        is_inlier[i] = std::hypot(d.x, d.y) <= options.ransac_px;
      }
    }
    std::vector<int64_t> outliers;
    int count = 0;
    for (size_t i = 0; i < ids.size(); ++i) {
      if (is_inlier[i]) {
        ++count;
      } else {
        outliers.push_back(ids[i]);
      }
    }
    tracker.Remove(outliers);
    for (int64_t id : outliers) point_of_track.erase(id);
    *T_cam_world = PoseFromRvecTvec(rvec, tvec);
    *inliers_out = count;
    return true;
  }

  // gt-pose: drops the tracks whose point reprojects farther than ransac_px from them (a
  // track that slid off its point); returns how many tracks with points remain.
  int DropOutlierTracks(const Pose& T_cam_world) {
    std::vector<int64_t> outliers;
    int kept = 0;
    for (const Track& t : tracker.tracks()) {
      const auto it = point_of_track.find(t.id);
      if (it == point_of_track.end()) continue;
      const Eigen::Vector3d in_cam = T_cam_world * points[it->second].position;
      if (in_cam.z() > 0 && (camera.Project(in_cam) - t.uv).norm() <= options.ransac_px) {
        ++kept;
      } else {
        outliers.push_back(t.id);
      }
    }
    tracker.Remove(outliers);
    for (int64_t id : outliers) point_of_track.erase(id);
    return kept;
  }

  bool IsKeyframe(int64_t index, const Pose& T_cam_world, int tracked) const {
    return tracked < options.keyframe_tracked_ratio * keyframe_tracked ||
           (Centre(T_cam_world) - Centre(keyframe_pose)).norm() >= options.keyframe_translation ||
           RotationDeg(T_cam_world, keyframe_pose) >= options.keyframe_rotation_deg ||
           index - keyframe_frame >= options.keyframe_max_gap;
  }

  // Whether the sensor depth around (u, v) spans a depth edge (or has holes): corners sit on
  // silhouettes, where the depth at the rounded pixel may belong to either surface.
  bool OnDepthEdge(const cv::Mat& depth, int u, int v) const {
    if (options.depth_edge_ratio <= 0) return false;
    float lo = std::numeric_limits<float>::infinity(), hi = 0;
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        const int x = std::clamp(u + du, 0, depth.cols - 1), y = std::clamp(v + dv, 0, depth.rows - 1);
        const float d = depth.at<float>(y, x);
        if (!(d > 0) || !std::isfinite(d)) return true;
        lo = std::min(lo, d);
        hi = std::max(hi, d);
      }
    }
    return hi > options.depth_edge_ratio * lo;
  }

  // rgbd: a point from the sensor depth at every track without one (off depth edges).
  void CreateDepthPoints(int64_t index, const Pose& T_cam_world, const cv::Mat& depth) {
    const Pose T_world_cam = T_cam_world.Inverse();
    for (const Track& t : tracker.tracks()) {
      if (point_of_track.count(t.id)) continue;
      const int u = static_cast<int>(std::lround(t.uv.x())), v = static_cast<int>(std::lround(t.uv.y()));
      if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) continue;
      const double z = depth.at<float>(v, u);
      if (!std::isfinite(z) || z < options.min_depth || z > options.max_depth) continue;
      if (OnDepthEdge(depth, u, v)) continue;
      FrontendPoint point;
      point.position = T_world_cam * camera.Unproject(t.uv, z);
      point.observations.emplace_back(index, t.uv);
      point.segment = segment;
      point_of_track[t.id] = static_cast<int>(points.size());
      points.push_back(std::move(point));
    }
  }

  // gt-pose: two-view points for the tracks whose baseline to their first keyframe
  // observation has enough parallax.
  void TriangulatePoints(int64_t index, const Pose& T_cam_world) {
    const Eigen::Matrix3d K_inv = camera.K().inverse();
    const Eigen::Matrix3d R_world_cam = T_cam_world.R().transpose();
    const double min_cos = std::cos(options.min_parallax_deg * kPi / 180.0);
    for (const Track& t : tracker.tracks()) {
      if (point_of_track.count(t.id)) continue;
      const auto first = first_observation.find(t.id);
      if (first == first_observation.end() || first->second.frame == index) continue;
      const FirstObservation& f = first->second;
      const Pose& T1 = keyframe_poses.at(f.frame);
      const Eigen::Vector3d ray1 = (T1.R().transpose() * (K_inv * f.uv.homogeneous())).normalized();
      const Eigen::Vector3d ray2 = (R_world_cam * (K_inv * t.uv.homogeneous())).normalized();
      if (ray1.dot(ray2) > min_cos) continue;
      const std::optional<Eigen::Vector3d> point = Triangulate(camera, T1, f.uv, T_cam_world, t.uv);
      if (!point) continue;
      // In front of both cameras within the depth range, and reprojected within ransac_px.
      const auto fits = [&](const Pose& T, const Eigen::Vector2d& uv) {
        const Eigen::Vector3d in_cam = T * *point;
        return in_cam.z() >= options.min_depth && in_cam.z() <= options.max_depth &&
               (camera.Project(in_cam) - uv).norm() < options.ransac_px;
      };
      const bool good = fits(T1, f.uv) && fits(T_cam_world, t.uv);
      if (!good) continue;
      FrontendPoint p;
      p.position = *point;
      p.observations.emplace_back(f.frame, f.uv);
      p.observations.emplace_back(index, t.uv);
      p.segment = segment;
      point_of_track[t.id] = static_cast<int>(points.size());
      points.push_back(std::move(p));
    }
  }

  void AddMapKeyframe(int64_t index, const Pose& T_cam_world) {
    keyframes.push_back(index);
    keyframe_segments.push_back(segment);
    keyframe_poses[index] = T_cam_world;
  }

  // The keyframe work: observations of tracked points, new corners, new points, local BA.
  void MakeKeyframe(int64_t index, const Pose& T_cam_world, const cv::Mat& depth) {
    AddMapKeyframe(index, T_cam_world);
    for (const Track& t : tracker.tracks()) {
      const auto it = point_of_track.find(t.id);
      if (it != point_of_track.end()) points[it->second].observations.emplace_back(index, t.uv);
    }
    if (Rgbd()) {
      tracker.Detect();
      CreateDepthPoints(index, T_cam_world, depth);
    } else {
      TriangulatePoints(index, T_cam_world);
      tracker.Detect();
      for (const Track& t : tracker.tracks()) {
        if (!point_of_track.count(t.id) && !first_observation.count(t.id)) {
          first_observation[t.id] = FirstObservation{index, t.uv};
        }
      }
    }
    LocalBundleAdjust();
    keyframe_pose = keyframe_poses.at(index);
    keyframe_frame = index;
    keyframe_tracked = TrackedPoints();
  }

  // The local bundle adjustment of the file comment, after a keyframe was added.
  void LocalBundleAdjust() {
    if (options.local_ba_window <= 0 || !Mono()) return;
    std::vector<int64_t> window;
    for (size_t k = keyframes.size(); k-- > 0 && static_cast<int>(window.size()) < options.local_ba_window;) {
      if (keyframe_segments[k] != segment) break;
      window.push_back(keyframes[k]);
    }
    std::reverse(window.begin(), window.end());
    const size_t held = 2;
    if (window.size() <= held) return;
    const std::unordered_set<int64_t> in_window(window.begin(), window.end());
    std::vector<int> local;
    for (int i = 0; i < static_cast<int>(points.size()); ++i) {
      const FrontendPoint& p = points[i];
      if (p.segment != segment || p.observations.size() < 2) continue;
      const bool seen = std::any_of(p.observations.begin(), p.observations.end(),
                                    [&](const auto& o) { return in_window.count(o.first) > 0; });
      if (seen) local.push_back(i);
    }
    if (local.empty()) return;
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    ceres::HuberLoss huber(options.ransac_px);
    PoseManifold manifold;
    std::unordered_map<int64_t, std::array<double, kPoseSize>> poses;
    std::vector<Eigen::Vector3d> positions(local.size());
    for (size_t j = 0; j < local.size(); ++j) {
      positions[j] = points[local[j]].position;
      for (const auto& [frame, uv] : points[local[j]].observations) {
        auto it = poses.find(frame);
        if (it == poses.end()) {
          it = poses.emplace(frame, std::array<double, kPoseSize>{}).first;
          PoseToBlock(keyframe_poses.at(frame), it->second.data());
        }
        problem.AddResidualBlock(new ReprojectionFactor(camera, uv, 1.0), &huber, it->second.data(), positions[j].data());
      }
    }
    for (auto& [frame, block] : poses) {
      problem.SetManifold(block.data(), &manifold);
      const size_t at = std::find(window.begin(), window.end(), frame) - window.begin();
      if (at < held || at >= window.size()) problem.SetParameterBlockConstant(block.data());
    }
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_SCHUR;
    solver.max_num_iterations = options.local_ba_iterations;
    solver.num_threads = 1;
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    if (!summary.IsSolutionUsable()) return;
    for (const auto& [frame, block] : poses) {
      if (in_window.count(frame)) keyframe_poses[frame] = PoseFromBlock(block.data());
    }
    // Observations that stay off their point are removed; a point without the newest
    // keyframe's observation no longer tracks.
    std::unordered_map<int, int64_t> track_of_point;
    for (const auto& [track, point] : point_of_track) track_of_point[point] = track;
    std::vector<int64_t> unlinked;
    for (size_t j = 0; j < local.size(); ++j) {
      FrontendPoint& p = points[local[j]];
      if (!positions[j].allFinite()) continue;
      p.position = positions[j];
      auto& obs = p.observations;
      obs.erase(std::remove_if(obs.begin(), obs.end(),
                               [&](const auto& o) {
                                 const Eigen::Vector3d c = keyframe_poses.at(o.first) * p.position;
                                 return !(c.z() > 0) || (camera.Project(c) - o.second).norm() > 2 * options.ransac_px;
                               }),
                obs.end());
      const bool current = !obs.empty() && obs.back().first == keyframes.back();
      const auto track = track_of_point.find(local[j]);
      if (!current && track != track_of_point.end()) unlinked.push_back(track->second);
    }
    for (int64_t id : unlinked) point_of_track.erase(id);
  }

  // Textureless start: none of the first max_init_frames frames of the sequence had
  // min_inliers usable corners.
  void CheckInitFrames(int64_t index, int usable) {
    best_usable = std::max(best_usable, usable);
    if (usable >= options.min_inliers || segment > 0 || index - init_start + 1 < options.max_init_frames) return;
    std::ostringstream frames;
    frames << (index == init_start ? "frame " + std::to_string(index)
                                   : "frames " + std::to_string(init_start) + "-" + std::to_string(index));
    BBC_THROW() << frames.str() << ": only " << best_usable << (Rgbd() ? " corners with depth" : " corners")
                << ", at least " << options.min_inliers
                << " needed (slam.frontend.min_inliers); is the sequence textureless?";
  }

  // mono: this frame becomes the initialization's reference (with enough corners).
  void StartReference(int64_t index, const Pose& pose) {
    tracker.Detect();
    const int corners = static_cast<int>(tracker.tracks().size());
    CheckInitFrames(index, corners);
    has_reference = corners >= options.min_inliers;
    reference_frame = index;
    reference_pose = pose;
    reference_uv.clear();
    for (const Track& t : tracker.tracks()) reference_uv[t.id] = t.uv;
  }

  // mono: the two-view initialization of the file comment; true when the map starts here.
  bool InitializeMono(int64_t index) {
    if (!has_reference) {
      StartReference(index, reference_pose);
      return false;
    }
    std::vector<cv::Point2d> a, b;
    std::vector<int64_t> ids;
    std::vector<double> angles;
    const Eigen::Matrix3d K_inv = camera.K().inverse();
    for (const Track& t : tracker.tracks()) {
      const auto it = reference_uv.find(t.id);
      if (it == reference_uv.end()) continue;
      a.emplace_back(it->second.x(), it->second.y());
      b.emplace_back(t.uv.x(), t.uv.y());
      ids.push_back(t.id);
      angles.push_back(RayAngleDeg(K_inv, it->second, t.uv));
    }
    if (static_cast<int>(ids.size()) < options.min_inliers) {
      // Too few tracks survived from the reference: start again from this frame.
      StartReference(index, reference_pose);
      return false;
    }
    if (Median(angles) < options.mono_init_parallax_deg) return false;
    const cv::Mat K = CameraMatrix(camera);
    cv::Mat mask;
    cv::Mat E = cv::findEssentialMat(a, b, K, cv::RANSAC, 0.999, options.ransac_px, mask);
    if (E.rows < 3 || E.cols != 3) return false;
    E = E.rowRange(0, 3).clone();  // the first of the stacked solutions
    cv::Mat R_cv, t_cv;
    if (cv::recoverPose(E, a, b, K, R_cv, t_cv, mask) < options.min_inliers) return false;
    // x_b = R x_a + t, |t| = 1: the pose of this frame relative to the reference.
    const Pose relative = PoseFromRt(R_cv, t_cv);
    struct Candidate {
      size_t k;
      Eigen::Vector3d in_reference;
    };
    std::vector<Candidate> candidates;
    std::vector<double> depths, parallaxes;
    const Pose identity = Pose::Identity();
    for (size_t k = 0; k < ids.size(); ++k) {
      if (!mask.at<uchar>(static_cast<int>(k))) continue;
      const Eigen::Vector2d ua(a[k].x, a[k].y), ub(b[k].x, b[k].y);
      const std::optional<Eigen::Vector3d> X = Triangulate(camera, identity, ua, relative, ub);
      if (!X) continue;
      const Eigen::Vector3d Xb = relative * *X;
      if (!(X->z() > 0) || !(Xb.z() > 0)) continue;
      if ((camera.Project(*X) - ua).norm() >= options.ransac_px || (camera.Project(Xb) - ub).norm() >= options.ransac_px) continue;
      const Eigen::Vector3d centre_b = -(relative.R().transpose() * relative.translation());
      const double cos_parallax = X->normalized().dot((*X - centre_b).normalized());
      const double parallax = std::acos(std::clamp(cos_parallax, -1.0, 1.0)) * 180.0 / kPi;
      parallaxes.push_back(parallax);
      if (parallax < options.min_parallax_deg / 2) continue;
      candidates.push_back({k, *X});
      depths.push_back(X->z());
    }
    // The true parallax (the rays from the two centres, rotation removed) decides: a
    // rotating camera passes the pixel test above with almost no baseline, and a small
    // baseline gives a map whose depths do not match its translations (bas-relief).
    if (Median(parallaxes) < options.mono_init_parallax_deg) return false;
    if (static_cast<int>(candidates.size()) < options.min_inliers) return false;
    // The map's scale: the points' median depth in the reference is mono_scene_depth.
    const double scale = options.mono_scene_depth / Median(depths);
    const Pose scaled(relative.rotation(), scale * relative.translation());
    const Pose T_b = scaled * reference_pose;
    const Pose reference_to_world = reference_pose.Inverse();
    AddMapKeyframe(reference_frame, reference_pose);
    AddMapKeyframe(index, T_b);
    for (const Candidate& c : candidates) {
      const Eigen::Vector3d X = scale * c.in_reference;
      if (X.z() < options.min_depth || X.z() > options.max_depth) continue;
      FrontendPoint p;
      p.position = reference_to_world * X;
      p.observations.emplace_back(reference_frame, Eigen::Vector2d(a[c.k].x, a[c.k].y));
      p.observations.emplace_back(index, Eigen::Vector2d(b[c.k].x, b[c.k].y));
      p.segment = segment;
      point_of_track[ids[c.k]] = static_cast<int>(points.size());
      points.push_back(std::move(p));
    }
    // The other tracks' baselines start at the reference; new corners' at this keyframe.
    for (const Track& t : tracker.tracks()) {
      const auto it = reference_uv.find(t.id);
      if (!point_of_track.count(t.id) && it != reference_uv.end()) first_observation[t.id] = {reference_frame, it->second};
    }
    tracker.Detect();
    for (const Track& t : tracker.tracks()) {
      if (!point_of_track.count(t.id) && !first_observation.count(t.id)) first_observation[t.id] = {index, t.uv};
    }
    has_reference = false;
    reference_uv.clear();
    LocalBundleAdjust();
    keyframe_pose = keyframe_poses.at(index);
    keyframe_frame = index;
    keyframe_tracked = TrackedPoints();
    return true;
  }
};

Odometry::Odometry(const FrontendOptions& options, const PinholeCamera& camera) {
  const std::string message = options.Validate();
  if (!message.empty()) BBC_THROW() << message;
  if (camera.width() <= 0 || camera.height() <= 0) {
    BBC_THROW() << "front end: camera of size " << camera.width() << "x" << camera.height();
  }
  impl_ = std::make_unique<Impl>(options, camera);
}

Odometry::~Odometry() = default;

FrameResult Odometry::Process(const cv::Mat& gray, const cv::Mat& depth, const std::optional<Pose>& gt_T_cam_world,
                              double timestamp) {
  Impl& m = *impl_;
  const int64_t index = m.frames;
  m.CheckInputs(index, gray, depth, gt_T_cam_world);
  FrameResult result;
  result.index = index;
  result.timestamp = timestamp;
  result.tracks = m.tracker.Track(gray);
  m.ForgetDeadTracks();

  if (!m.initialized && m.Mono()) {
    if (!m.InitializeMono(index)) {
      ++m.frames;
      result.initialized = false;
      result.tracks = 0;
      return result;
    }
    m.initialized = true;
    m.recent.clear();
    result.T_cam_world = m.keyframe_poses.at(index);
    result.keyframe = true;
    result.tracks = static_cast<int>(m.tracker.tracks().size());
    result.inliers = m.TrackedPoints();
  } else if (!m.initialized) {
    const Pose T_cam_world = m.Rgbd() ? Pose::Identity() : *gt_T_cam_world;
    m.MakeKeyframe(index, T_cam_world, depth);
    const int usable = m.Rgbd() ? m.TrackedPoints() : static_cast<int>(m.tracker.tracks().size());
    m.CheckInitFrames(index, usable);
    if (usable < m.options.min_inliers) {
      // Not enough to start on: forget this frame and try the next one.
      m.points.clear();
      m.keyframes.clear();
      m.keyframe_segments.clear();
      m.keyframe_poses.clear();
      m.point_of_track.clear();
      m.first_observation.clear();
      m.tracker.Clear();
      ++m.frames;
      result.initialized = false;
      result.tracks = 0;
      return result;
    }
    m.initialized = true;
    result.T_cam_world = T_cam_world;
    result.keyframe = true;
    result.tracks = static_cast<int>(m.tracker.tracks().size());
    result.inliers = m.TrackedPoints();
  } else {
    const Pose prediction = m.Predict();
    Pose T_cam_world = m.Tracks() ? prediction : *gt_T_cam_world;
    bool lost = result.tracks < m.options.min_inliers;
    if (m.Tracks() && !lost) lost = !m.SolvePose(prediction, &T_cam_world, &result.inliers);
    if (!m.Tracks()) result.inliers = m.DropOutlierTracks(T_cam_world);
    if (lost) {
      // rgbd and mono keep the prediction; a new segment starts at this frame.
      if (m.Tracks()) T_cam_world = prediction;
      ++m.lost;
      ++m.segment;
      m.tracker.Clear();
      m.point_of_track.clear();
      m.first_observation.clear();
      result.lost = true;
      if (m.Mono()) {
        // A new two-view initialization, its reference this frame at the predicted pose.
        m.initialized = false;
        m.init_start = index;
        m.StartReference(index, T_cam_world);
      } else {
        result.keyframe = true;
      }
    } else {
      result.keyframe = m.IsKeyframe(index, T_cam_world, result.inliers);
    }
    if (result.keyframe) {
      m.MakeKeyframe(index, T_cam_world, depth);
      T_cam_world = m.keyframe_poses.at(index);
    }
    result.T_cam_world = T_cam_world;
  }
  m.recent.push_back(result.T_cam_world);
  if (m.recent.size() > 2) m.recent.erase(m.recent.begin());
  ++m.frames;
  return result;
}

const std::vector<FrontendPoint>& Odometry::points() const { return impl_->points; }
const std::vector<int64_t>& Odometry::keyframes() const { return impl_->keyframes; }
int Odometry::lost_count() const { return impl_->lost; }
int Odometry::segments() const { return impl_->segment + 1; }
const FrontendOptions& Odometry::options() const { return impl_->options; }

Pose Odometry::KeyframePose(int64_t frame) const {
  const auto it = impl_->keyframe_poses.find(frame);
  if (it == impl_->keyframe_poses.end()) BBC_THROW() << "front end: frame " << frame << " is not a keyframe";
  return it->second;
}

}  // namespace bbc
