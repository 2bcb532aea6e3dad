#include "slam/sparse_depth_factors.h"

#include <cmath>
#include <utility>

#include "common/check.h"
#include "slam/depth_sampling.h"
#include "slam/pose_manifold.h"
#include "slam/robust_rows.h"

namespace bbc {

using namespace factor_internal;

// ---- SparseDepthWeightFactor ----

SparseDepthWeightFactor::SparseDepthWeightFactor(const BasisDepth* basis_depth, const PinholeCamera& camera,
                                                 const DepthFactorOptions& options)
    : basis_depth_(basis_depth), camera_(camera), options_(options) {
  CheckBasisDepth(basis_depth, camera, "SparseDepthWeightFactor");
  CheckOptions(options, "SparseDepthWeightFactor");
  set_num_residuals(1);
  *mutable_parameter_block_sizes() = {kPoseSize, 3, basis_depth->num_bases()};
}

bool SparseDepthWeightFactor::Compute(double const* const* parameters, double* residual, double** jacobians) const {
  Eigen::Matrix<double, 3, kPoseSize> d_cam_d_pose;
  Eigen::Matrix3d d_cam_d_point;
  const Eigen::Vector3d point_in_cam =
      TransformToCamera(parameters[0], Eigen::Map<const Eigen::Vector3d>(parameters[1]),
                        jacobians ? &d_cam_d_pose : nullptr, jacobians ? &d_cam_d_point : nullptr);
  DepthSample s;
  if (!ProjectAndSample(*basis_depth_, camera_, options_, point_in_cam, &s)) return false;
  const Eigen::Map<const Eigen::VectorXd> weights(parameters[2], basis_depth_->num_bases());
  residual[0] = (point_in_cam.z() - s.bases.dot(weights)) / options_.sigma;
  if (!std::isfinite(residual[0])) return false;
  if (!jacobians) return true;
  const Eigen::RowVector3d d_res_d_cam = ResidualByCameraPoint(s, weights, options_.sigma);
  if (jacobians[0]) Eigen::Map<Eigen::Matrix<double, 1, kPoseSize>>{jacobians[0]} = d_res_d_cam * d_cam_d_pose;
  if (jacobians[1]) Eigen::Map<Eigen::RowVector3d>{jacobians[1]} = d_res_d_cam * d_cam_d_point;
  if (jacobians[2]) {
    Eigen::Map<Eigen::RowVectorXd>(jacobians[2], basis_depth_->num_bases()) = -s.bases.transpose() / options_.sigma;
  }
  return true;
}

bool SparseDepthWeightFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  if (!Compute(parameters, residuals, jacobians)) SetSwitchedOff(*this, residuals, jacobians);
  return true;
}

bool SparseDepthWeightFactor::Valid(double const* const* parameters) const {
  double residual;
  return Compute(parameters, &residual, nullptr);
}

// ---- FixedPointsDepthWeightFactor ----

FixedPointsDepthWeightFactor::FixedPointsDepthWeightFactor(Eigen::VectorXd depths, RowMajorMatrix bases, double sigma,
                                                           std::shared_ptr<const ceres::LossFunction> loss)
    : depths_(std::move(depths)), bases_(std::move(bases)), sigma_(sigma), loss_(std::move(loss)) {
  BBC_CHECK(sigma > 0 && std::isfinite(sigma)) << "FixedPointsDepthWeightFactor: sigma = " << sigma << ": must be > 0";
  BBC_CHECK(bases_.rows() > 0 && bases_.cols() > 0) << "FixedPointsDepthWeightFactor: no rows or no bases";
  BBC_CHECK_EQ(depths_.size(), bases_.rows()) << "FixedPointsDepthWeightFactor: one depth per row";
  set_num_residuals(static_cast<int>(bases_.rows()));
  *mutable_parameter_block_sizes() = {static_cast<int32_t>(bases_.cols())};
}

bool FixedPointsDepthWeightFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::VectorXd> weights(parameters[0], bases_.cols());
  Eigen::Map<Eigen::VectorXd> r(residuals, num_residuals());
  r.noalias() = (depths_ - bases_ * weights) / sigma_;
  if (jacobians && jacobians[0]) Eigen::Map<RowMajorMatrix>(jacobians[0], bases_.rows(), bases_.cols()) = -bases_ / sigma_;
  if (loss_) ApplyRobustLossPerRow(*loss_, num_residuals(), parameter_block_sizes(), residuals, jacobians);
  return r.allFinite();
}

}  // namespace bbc
