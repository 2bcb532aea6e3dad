#pragma once

// The sparse depth weight factors (docs/design.md, "The SLAM maths"; the paper's Eq. (9),
// whitened by sigma, with an optional robust loss): a map point's depth in a keyframe against
// the keyframe's fitted depth there, with the pose, the point and the weights variable (GBA,
// marginalization) or the pose and the points held constant (LBA). Analytic Jacobians w.r.t.
// the ambient parameters (a pose block has 7, see pose_manifold.h); a point behind the
// camera, outside the image or on an unconfident pixel gives residual 0 and zero Jacobians
// (Valid() says so) rather than NaN. The factors keep a pointer to their BasisDepth, which
// must outlive them.

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <memory>

#include "common/camera.h"
#include "runtime/basis_depth.h"
#include "slam/depth_factor_options.h"

namespace bbc {

// Sparse depth weight factor: r = (z(T_i X_k) − B_i(π(T_i X_k))ᵀ w_i) / sigma.
// Parameter blocks: T_cam_world of frame i [7], point_in_world X_k [3], weights w_i [N].
class SparseDepthWeightFactor : public ceres::CostFunction {
 public:
  // `camera` must have the size of `basis_depth`; throws bbc::Error otherwise, or when the
  // options are invalid or N is 0 or above kMaxFactorBases.
  SparseDepthWeightFactor(const BasisDepth* basis_depth, const PinholeCamera& camera,
                          const DepthFactorOptions& options = {});

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  // False when the residual is switched off (see the file comment).
  bool Valid(double const* const* parameters) const;

 private:
  // The residual (and Jacobians where asked); false when the residual is switched off.
  bool Compute(double const* const* parameters, double* residual, double** jacobians) const;

  const BasisDepth* basis_depth_;
  PinholeCamera camera_;
  DepthFactorOptions options_;
};

// The sparse depth factors of one keyframe with its pose and the map points held constant
// (LBA): r_k = (z_k − B(x_k)ᵀ w) / sigma with the point's depth z_k = z(T X_k) and its pixel
// x_k = π(T X_k) fixed, so B(x_k) is sampled once: SparseDepthWeightFactor's residuals and
// weight Jacobians at that pose and those points. One block: w [N]; one residual per row.
// With a loss, it is applied per row.
class FixedPointsDepthWeightFactor : public ceres::CostFunction {
 public:
  // depths: z_k (size S); bases: B(x_k)ᵀ as rows (S × N). Throws bbc::Error on inconsistent
  // sizes or a sigma that is not positive.
  FixedPointsDepthWeightFactor(Eigen::VectorXd depths, Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> bases,
                               double sigma, std::shared_ptr<const ceres::LossFunction> loss = nullptr);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::VectorXd depths_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> bases_;
  double sigma_;
  std::shared_ptr<const ceres::LossFunction> loss_;
};

}  // namespace bbc
