// The front end's local bundle adjustment (frontend/odometry.h, mono): Ceres over the last
// keyframes of the segment and the points they observe, with bbc_slam's reprojection factor.

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_set>
#include <utility>

#include "frontend/odometry_state.h"
#include "slam/point_factors.h"
#include "slam/pose_manifold.h"

namespace bbc {

using namespace frontend_internal;

// The local bundle adjustment of the file comment, after a keyframe was added.
void Odometry::Impl::LocalBundleAdjust(size_t held) {
  if (options.local_ba_window <= 0 || !Mono()) return;
  std::vector<int64_t> window;
  for (size_t k = keyframes.size(); k-- > 0 && static_cast<int>(window.size()) < options.local_ba_window;) {
    if (keyframe_segments[k] != segment) break;
    window.push_back(keyframes[k]);
  }
  std::reverse(window.begin(), window.end());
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
  // Observations that stay off their point, or whose point left [min_depth, max_depth] (an
  // ill-conditioned point can run off far away), are removed; a point without the newest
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
                               // With one pose held the scale is free until RefineInitialization
                               // rescales: no depth range then.
                               const bool in_range = held < 2 || (c.z() >= options.min_depth && c.z() <= options.max_depth);
                               return !(c.z() > 0) || !in_range || (camera.Project(c) - o.second).norm() > 2 * options.ransac_px;
                             }),
              obs.end());
    const bool current = !obs.empty() && obs.back().first == keyframes.back();
    const auto track = track_of_point.find(local[j]);
    if (!current && track != track_of_point.end()) unlinked.push_back(track->second);
  }
  for (int64_t id : unlinked) point_of_track.erase(id);
}

void Odometry::Impl::RefineInitialization() {
  if (keyframes.size() < 2) return;
  const int64_t reference = keyframes[keyframes.size() - 2], current = keyframes.back();
  LocalBundleAdjust(/*held=*/1);
  // The adjustment leaves the scale free (one pose held): back to the initialization's.
  const Pose& T_ref = keyframe_poses.at(reference);
  std::vector<double> depths;
  for (const FrontendPoint& p : points) {
    if (p.segment != segment) continue;
    const double z = (T_ref * p.position).z();
    if (z > 0) depths.push_back(z);
  }
  if (depths.empty()) return;
  const double scale = options.mono_scene_depth / Median(std::move(depths));
  if (!(scale > 0) || !std::isfinite(scale)) return;
  const Pose ref_to_world = T_ref.Inverse();
  for (FrontendPoint& p : points) {
    if (p.segment == segment) p.position = ref_to_world * (scale * (T_ref * p.position));
  }
  const Pose relative = keyframe_poses.at(current) * ref_to_world;
  keyframe_poses[current] = Pose(relative.rotation(), scale * relative.translation()) * T_ref;
}

}  // namespace bbc
