// The point factors of slam/point_factors.h: reprojection, scale anchor, point prior
// (docs/design.md, "SLAM side").

#include "slam/point_factors.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "common/check.h"
#include "slam/pose_manifold.h"

namespace bbc {

// ---- ReprojectionFactor ----

ReprojectionFactor::ReprojectionFactor(const PinholeCamera& camera, const Eigen::Vector2d& observed, double sigma_px)
    : camera_(camera), observed_(observed), sigma_px_(sigma_px) {
  BBC_CHECK(sigma_px > 0) << "ReprojectionFactor: sigma_px = " << sigma_px << ": must be > 0";
  BBC_CHECK(observed.allFinite()) << "ReprojectionFactor: non-finite observation";
  set_num_residuals(2);
  *mutable_parameter_block_sizes() = {kPoseSize, 3};
}

bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Matrix<double, 3, kPoseSize> d_cam_d_pose;
  Eigen::Matrix3d d_cam_d_point;
  const Eigen::Vector3d point_in_cam =
      TransformToCamera(parameters[0], Eigen::Map<const Eigen::Vector3d>(parameters[1]), jacobians ? &d_cam_d_pose : nullptr,
                        jacobians ? &d_cam_d_point : nullptr);
  Eigen::Map<Eigen::Vector2d> r(residuals);
  if (!point_in_cam.allFinite() || !(point_in_cam.z() >= kMinPointDepth)) {
    r.setZero();
    if (jacobians && jacobians[0]) std::fill(jacobians[0], jacobians[0] + 2 * kPoseSize, 0.0);
    if (jacobians && jacobians[1]) std::fill(jacobians[1], jacobians[1] + 6, 0.0);
    return true;
  }
  r = (camera_.Project(point_in_cam) - observed_) / sigma_px_;
  if (!jacobians) return true;
  const Eigen::Matrix<double, 2, 3> d_res_d_cam = camera_.ProjectionJacobian(point_in_cam) / sigma_px_;
  if (jacobians[0]) Eigen::Map<Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor>>{jacobians[0]} = d_res_d_cam * d_cam_d_pose;
  if (jacobians[1]) Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>{jacobians[1]} = d_res_d_cam * d_cam_d_point;
  return true;
}

// ---- SensorDepthFactor ----

SensorDepthFactor::SensorDepthFactor(double depth, double sigma_at_1m) : depth_(depth), sigma_(sigma_at_1m * depth * depth) {
  BBC_CHECK(depth > 0 && std::isfinite(depth)) << "SensorDepthFactor: depth = " << depth << ": must be > 0";
  BBC_CHECK(sigma_at_1m > 0 && std::isfinite(sigma_at_1m)) << "SensorDepthFactor: sigma = " << sigma_at_1m << ": must be > 0";
  set_num_residuals(1);
  *mutable_parameter_block_sizes() = {kPoseSize, 3};
}

bool SensorDepthFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Matrix<double, 3, kPoseSize> d_cam_d_pose;
  Eigen::Matrix3d d_cam_d_point;
  const Eigen::Vector3d point_in_cam =
      TransformToCamera(parameters[0], Eigen::Map<const Eigen::Vector3d>(parameters[1]), jacobians ? &d_cam_d_pose : nullptr,
                        jacobians ? &d_cam_d_point : nullptr);
  if (!point_in_cam.allFinite() || !(point_in_cam.z() >= kMinPointDepth)) {
    residuals[0] = 0;
    if (jacobians && jacobians[0]) std::fill(jacobians[0], jacobians[0] + kPoseSize, 0.0);
    if (jacobians && jacobians[1]) std::fill(jacobians[1], jacobians[1] + 3, 0.0);
    return true;
  }
  residuals[0] = (point_in_cam.z() - depth_) / sigma_;
  if (!jacobians) return true;
  if (jacobians[0]) Eigen::Map<Eigen::Matrix<double, 1, kPoseSize>>{jacobians[0]} = d_cam_d_pose.row(2) / sigma_;
  if (jacobians[1]) Eigen::Map<Eigen::Matrix<double, 1, 3>>{jacobians[1]} = d_cam_d_point.row(2) / sigma_;
  return true;
}

// ---- ScaleAnchorFactor ----

ScaleAnchorFactor::ScaleAnchorFactor(std::vector<double> distances, double sigma)
    : distances_(std::move(distances)), sigma_(sigma) {
  BBC_CHECK(sigma > 0) << "ScaleAnchorFactor: sigma = " << sigma << ": must be > 0";
  BBC_CHECK(!distances_.empty()) << "ScaleAnchorFactor: no distance";
  set_num_residuals(static_cast<int>(distances_.size()));
  mutable_parameter_block_sizes()->assign(distances_.size() + 1, kPoseSize);
}

bool ScaleAnchorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int n = num_residuals();
  Eigen::Matrix<double, 3, kPoseSize> d_center0, d_center;
  const Eigen::Vector3d center0 = TransformToWorld(parameters[0], Eigen::Vector3d::Zero(), jacobians ? &d_center0 : nullptr);
  if (jacobians) {
    for (int k = 0; k <= n; ++k) {
      if (jacobians[k]) std::fill(jacobians[k], jacobians[k] + n * kPoseSize, 0.0);
    }
  }
  for (int k = 1; k <= n; ++k) {
    const Eigen::Vector3d delta = TransformToWorld(parameters[k], Eigen::Vector3d::Zero(), jacobians ? &d_center : nullptr) - center0;
    const double norm = delta.norm();
    residuals[k - 1] = (norm - distances_[k - 1]) / sigma_;
    if (!jacobians) continue;
    const Eigen::RowVector3d d_res_d_delta = norm > 0 ? Eigen::RowVector3d(delta.transpose() / (norm * sigma_)) : Eigen::RowVector3d::Zero();
    // Row k − 1 of the row-major n × 7 Jacobians.
    if (jacobians[0]) Eigen::Map<Eigen::Matrix<double, 1, kPoseSize>>{jacobians[0] + (k - 1) * kPoseSize} = -d_res_d_delta * d_center0;
    if (jacobians[k]) Eigen::Map<Eigen::Matrix<double, 1, kPoseSize>>{jacobians[k] + (k - 1) * kPoseSize} = d_res_d_delta * d_center;
  }
  return Eigen::Map<const Eigen::VectorXd>(residuals, n).allFinite();
}

// ---- PointPriorFactor ----

PointPriorFactor::PointPriorFactor(const Eigen::Vector3d& point0, double sigma) : point0_(point0), sigma_(sigma) {
  BBC_CHECK(sigma > 0) << "PointPriorFactor: sigma = " << sigma << ": must be > 0";
  set_num_residuals(3);
  *mutable_parameter_block_sizes() = {3};
}

bool PointPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Map<Eigen::Vector3d>{residuals} = (Eigen::Map<const Eigen::Vector3d>(parameters[0]) - point0_) / sigma_;
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>{jacobians[0]} = Eigen::Matrix3d::Identity() / sigma_;
  }
  return true;
}

}  // namespace bbc
