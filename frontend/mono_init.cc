// The monocular two-view initialization of the front end (frontend/odometry.h).

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "frontend/odometry_state.h"

namespace bbc {

using namespace frontend_internal;

// mono: this frame becomes the initialization's reference (with enough corners).
void Odometry::Impl::StartReference(int64_t index, const Pose& pose) {
  tracker.Detect();
  const int corners = static_cast<int>(tracker.tracks().size());
  CheckInitFrames(index, corners);
  has_reference = corners >= options.min_inliers;
  reference_frame = index;
  reference_pose = pose;
  reference_uv.clear();
  for (const Track& t : tracker.tracks()) reference_uv[t.id] = t.uv;
  reference_pyramid = tracker.pyramid();
}

// mono: the two-view initialization of the file comment; true when the map starts here.
bool Odometry::Impl::InitializeMono(int64_t index) {
  if (!has_reference) {
    StartReference(index, reference_pose);
    return false;
  }
  if (options.realign_px > 0) tracker.Realign(reference_pyramid, reference_uv, options.realign_px);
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
  reference_pyramid.clear();
  RefineInitialization();
  BecomeLastKeyframe(index);
  return true;
}

}  // namespace bbc
