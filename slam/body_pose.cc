// Factors over a body pose (slam/body_pose.h).

#include "slam/body_pose.h"

#include <ceres/autodiff_cost_function.h>

#include <Eigen/Geometry>
#include <array>

#include "common/check.h"

namespace bbc {
namespace {

// camera = [t, q] of (T_world_body · T_body_cam)⁻¹ for body = [p, q] of T_world_body.
struct BodyToCamera {
  Eigen::Quaterniond q_body_cam;
  Eigen::Vector3d t_body_cam;
  template <class T>
  bool operator()(const T* body, T* camera) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p(body);
    const Eigen::Map<const Eigen::Quaternion<T>> q_world_body(body + 3);
    const Eigen::Quaternion<T> q_world_cam = q_world_body * q_body_cam.cast<T>();
    const Eigen::Matrix<T, 3, 1> t_world_cam = q_world_body * t_body_cam.cast<T>() + p;
    const Eigen::Quaternion<T> q_cam_world = q_world_cam.conjugate();
    const Eigen::Matrix<T, 3, 1> t_cam_world = -(q_cam_world * t_world_cam);
    for (int k = 0; k < 3; ++k) camera[k] = t_cam_world[k];
    camera[3] = q_cam_world.x();
    camera[4] = q_cam_world.y();
    camera[5] = q_cam_world.z();
    camera[6] = q_cam_world.w();
    return true;
  }
};

}  // namespace

void CameraBlockFromBody(const double* body, const Pose& T_body_cam, double* camera, PoseBlockJacobian* d_camera_d_body) {
  ceres::AutoDiffCostFunction<BodyToCamera, kPoseSize, kPoseSize> f(
      new BodyToCamera{T_body_cam.rotation(), T_body_cam.translation()});
  double* jacobians[1] = {d_camera_d_body ? d_camera_d_body->data() : nullptr};
  const double* parameters[1] = {body};
  f.Evaluate(parameters, camera, d_camera_d_body ? jacobians : nullptr);
}

Pose CameraPoseFromBodyBlock(const double* body, const Pose& T_body_cam) {
  double camera[kPoseSize];
  CameraBlockFromBody(body, T_body_cam, camera);
  return PoseFromBlock(camera);
}

void BodyBlockFromCameraPose(const Pose& T_cam_world, const Pose& T_body_cam, double* body) {
  // T_world_body = T_world_cam · T_cam_body; its [t, q] has the camera block's layout.
  PoseToBlock(T_cam_world.Inverse() * T_body_cam.Inverse(), body);
}

BodyPoseCost::BodyPoseCost(std::unique_ptr<ceres::CostFunction> inner, std::vector<bool> is_body, const Pose& T_body_cam)
    : inner_(std::move(inner)), is_body_(std::move(is_body)), T_body_cam_(T_body_cam) {
  BBC_CHECK_EQ(is_body_.size(), inner_->parameter_block_sizes().size()) << "BodyPoseCost: one flag per parameter block";
  for (size_t k = 0; k < is_body_.size(); ++k) {
    BBC_CHECK(!is_body_[k] || inner_->parameter_block_sizes()[k] == kPoseSize) << "BodyPoseCost: block " << k << " is not a pose";
  }
  set_num_residuals(inner_->num_residuals());
  *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
}

bool BodyPoseCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const size_t n = is_body_.size();
  const int rows = num_residuals();
  std::vector<std::array<double, kPoseSize>> camera(n);
  std::vector<PoseBlockJacobian> d_camera(n);
  std::vector<const double*> inner_parameters(parameters, parameters + n);
  for (size_t k = 0; k < n; ++k) {
    if (!is_body_[k]) continue;
    CameraBlockFromBody(parameters[k], T_body_cam_, camera[k].data(), jacobians && jacobians[k] ? &d_camera[k] : nullptr);
    inner_parameters[k] = camera[k].data();
  }
  if (!jacobians) return inner_->Evaluate(inner_parameters.data(), residuals, nullptr);
  // The inner Jacobians of the body blocks w.r.t. their camera blocks, then chained.
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, kPoseSize, Eigen::RowMajor>> d_camera_r(n);
  std::vector<double*> inner_jacobians(jacobians, jacobians + n);
  for (size_t k = 0; k < n; ++k) {
    if (!is_body_[k] || !jacobians[k]) continue;
    d_camera_r[k].resize(rows, kPoseSize);
    inner_jacobians[k] = d_camera_r[k].data();
  }
  if (!inner_->Evaluate(inner_parameters.data(), residuals, inner_jacobians.data())) return false;
  for (size_t k = 0; k < n; ++k) {
    if (!is_body_[k] || !jacobians[k]) continue;
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kPoseSize, Eigen::RowMajor>>(jacobians[k], rows, kPoseSize) =
        d_camera_r[k] * d_camera[k];
  }
  return true;
}

}  // namespace bbc
