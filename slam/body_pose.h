#pragma once

// Factors over a body pose (docs/design.md, "The plug-in"): a visual-inertial host optimizes
// its body's pose T_world_body, the camera sits at a fixed T_body_cam on it. Every factor of
// slam/ is written over camera pose blocks [t, q] of T_cam_world (pose_manifold.h); these turn
// a body block [p, q] of T_world_body (same layout: position, Eigen quaternion x y z w) into
// that camera block, T_cam_world = (T_world_body · T_body_cam)⁻¹, with its exact Jacobian.

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "common/pose.h"
#include "slam/pose_manifold.h"

namespace bbc {

using PoseBlockJacobian = Eigen::Matrix<double, kPoseSize, kPoseSize, Eigen::RowMajor>;

// The camera pose block of the body block `body`; `d_camera_d_body` (may be null) w.r.t. the
// body block's 7 ambient numbers.
void CameraBlockFromBody(const double* body, const Pose& T_body_cam, double* camera, PoseBlockJacobian* d_camera_d_body = nullptr);
// T_cam_world of a body block, and the body block of a camera pose.
Pose CameraPoseFromBodyBlock(const double* body, const Pose& T_body_cam);
void BodyBlockFromCameraPose(const Pose& T_cam_world, const Pose& T_body_cam, double* body);

// `inner`, a cost over camera pose blocks, evaluated on body blocks where `is_body[k]`
// (its other parameter blocks pass through): camera blocks from CameraBlockFromBody, the
// Jacobians chained (∂r/∂body = ∂r/∂camera · ∂camera/∂body).
class BodyPoseCost : public ceres::CostFunction {
 public:
  BodyPoseCost(std::unique_ptr<ceres::CostFunction> inner, std::vector<bool> is_body, const Pose& T_body_cam);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  std::vector<bool> is_body_;
  Pose T_body_cam_;
};

}  // namespace bbc
