// The front end's new map points (frontend/odometry.h): from the sensor depth at the tracks
// (rgbd, off depth edges) and by two-view triangulation at keyframes (gt-pose, mono).

#include <algorithm>
#include <cmath>
#include <limits>

#include "frontend/odometry_state.h"

namespace bbc {

using namespace frontend_internal;

namespace {

// Whether the sensor depth around (u, v) spans a depth edge (or has holes): corners sit on
// silhouettes, where the depth at the rounded pixel may belong to either surface.
bool OnDepthEdge(const cv::Mat& depth, int u, int v, double edge_ratio) {
  if (edge_ratio <= 0) return false;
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
  return hi > edge_ratio * lo;
}

}  // namespace

double UsableSensorDepth(const cv::Mat& depth, const Eigen::Vector2d& uv, const FrontendOptions& options, bool bilinear) {
  if (depth.empty() || depth.type() != CV_32F || depth.cols < 2 || depth.rows < 2) return 0;
  const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
  if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return 0;
  const double z = depth.at<float>(v, u);
  if (!std::isfinite(z) || z < options.min_depth || z > options.max_depth) return 0;
  if (OnDepthEdge(depth, u, v, options.depth_edge_ratio)) return 0;
  if (!bilinear || !(options.depth_edge_ratio > 0)) return z;
  // Off a depth edge the 3x3 pixels around (u, v) are one surface (and hole-free).
  const int x0 = std::clamp(static_cast<int>(std::floor(uv.x())), 0, depth.cols - 2);
  const int y0 = std::clamp(static_cast<int>(std::floor(uv.y())), 0, depth.rows - 2);
  const double ax = std::clamp(uv.x() - x0, 0.0, 1.0), ay = std::clamp(uv.y() - y0, 0.0, 1.0);
  return (1 - ay) * ((1 - ax) * depth.at<float>(y0, x0) + ax * depth.at<float>(y0, x0 + 1)) +
         ay * ((1 - ax) * depth.at<float>(y0 + 1, x0) + ax * depth.at<float>(y0 + 1, x0 + 1));
}

// rgbd: a point from the sensor depth at every track without one (off depth edges).
void Odometry::Impl::CreateDepthPoints(int64_t index, const Pose& T_cam_world, const cv::Mat& depth) {
  const Pose T_world_cam = T_cam_world.Inverse();
  for (const Track& t : tracker.tracks()) {
    if (point_of_track.count(t.id)) continue;
    const double z = UsableSensorDepth(depth, t.uv, options);
    if (z == 0) continue;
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
void Odometry::Impl::TriangulatePoints(int64_t index, const Pose& T_cam_world) {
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

}  // namespace bbc
