#pragma once

// The relative depth weight factors (docs/design.md, "The SLAM maths"; the paper's
// Eq. (10)–(11), whitened by sigma, with an optional robust loss): a pixel of keyframe i
// back-projected with its fitted depth and moved to keyframe j (Eq. (10)), compared with j's
// fitted depth there (Eq. (11)) — one pixel with both poses variable, many pixels of a pair
// with the poses held constant (LBA) or variable (GBA, marginalization). Analytic Jacobians
// w.r.t. the ambient parameters (a pose block has 7, see pose_manifold.h); a row that leaves
// image j, lands on an unconfident pixel or across a depth edge (a test not in the paper)
// gives residual 0 and zero Jacobians.
// The factors keep pointers to their BasisDepths, which must outlive them.

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "runtime/basis_depth.h"
#include "slam/depth_factor_options.h"
#include "slam/pose_manifold.h"

namespace bbc {

// Relative depth weight factor: pixel p of frame i back-projected with depth B_i(p)ᵀ w_i,
// moved to frame j, r = (z(X_cj) − B_j(π(X_cj))ᵀ w_j) / sigma. Blocks: T_cam_world of i [7],
// T_cam_world of j [7], w_i [N_i], w_j [N_j]. Both frames share `camera`. A pixel outside
// image i or below min_confidence there makes the factor invalid for good.
class RelativeDepthWeightFactor : public ceres::CostFunction {
 public:
  RelativeDepthWeightFactor(const BasisDepth* basis_depth_i, const BasisDepth* basis_depth_j,
                            const PinholeCamera& camera, const Eigen::Vector2d& pixel_in_i,
                            const DepthFactorOptions& options = {});

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  bool Valid(double const* const* parameters) const;

 private:
  bool Compute(double const* const* parameters, double* residual, double** jacobians) const;

  const BasisDepth* basis_depth_j_;
  PinholeCamera camera_;
  DepthFactorOptions options_;
  bool pixel_valid_ = false;
  // B_i(p) and π⁻¹(p) = ((u − cx)/fx, (v − cy)/fy, 1), fixed for the factor's life.
  Eigen::VectorXd bases_at_pixel_;
  Eigen::Vector3d ray_;
};

// The state the relative block factors share: frame i's bases B_i(p_k)ᵀ as rows (S × N_i)
// and rays π⁻¹(p_k) (3 × S) at its pixels, and frame j's prediction (its interleaved bases for
// sampling, its BasisDepth for the confidence).
struct RelativeRows {
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> bases_i;
  Eigen::Matrix3Xd rays_i;
  const BasisDepth* basis_depth_j = nullptr;
  std::shared_ptr<const InterleavedBases> bases_j;
  PinholeCamera camera;
  DepthFactorOptions options;
  std::shared_ptr<const ceres::LossFunction> loss;

  // Throws bbc::Error (naming `what`) on inconsistent sizes or invalid options.
  void Check(const char* what) const;
  // The same state with the given rows only, in that order.
  RelativeRows Select(const std::vector<int>& rows, const char* what) const;
};

// The relative depth factors of many pixels p_k of frame i in frame j with both poses held
// constant (LBA): r_k = (z(X_k) − B_j(π(X_k))ᵀ w_j) / sigma, X_k = R_ji (B_i(p_k)ᵀ w_i) π⁻¹(p_k) + t_ji,
// the same residuals and weight Jacobians as RelativeDepthWeightFactor at those poses, for a
// fraction of the work: the relative pose is applied once per pair, not once per row, and
// frame j's bases are read interleaved. Blocks: w_i [N_i], w_j [N_j]; one residual per row.
// A row that leaves image j, lands below min_confidence there or in a cell across a depth
// edge (max_cell_depth_ratio) gives 0 and zero Jacobians;
// evaluation fails where a row's depth in i or in j is below min_depth, so that a solver
// rejects such a step (a switched-off row would cost nothing). With a loss, it is applied per
// row (ApplyRobustLossPerRow).
class FixedPoseRelativeDepthFactor : public ceres::CostFunction {
 public:
  enum class RowStatus { kValid, kOff, kInfeasible };

  // bases_i: B_i(p_k)ᵀ as rows (S × N_i); rays_i: π⁻¹(p_k) = ((u − cx)/fx, (v − cy)/fy, 1)
  // (3 × S); T_j_i: frame i's camera to frame j's. `bases_j` is the interleaved copy of
  // `basis_depth_j` (whose confidence is read). Throws bbc::Error on inconsistent sizes.
  FixedPoseRelativeDepthFactor(Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> bases_i,
                               const Eigen::Matrix3Xd& rays_i, const Pose& T_j_i, const BasisDepth* basis_depth_j,
                               std::shared_ptr<const InterleavedBases> bases_j, const PinholeCamera& camera,
                               const DepthFactorOptions& options = {},
                               std::shared_ptr<const ceres::LossFunction> loss = nullptr);
  FixedPoseRelativeDepthFactor(RelativeRows rows, const Pose& T_j_i);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  // Row k alone, without the loss; the Jacobian rows may be null.
  RowStatus EvaluateRow(int k, const double* weights_i, const double* weights_j, double* residual, double* d_res_d_wi,
                        double* d_res_d_wj) const;
  // The factor of the given rows only (their order kept), with the same loss.
  std::unique_ptr<FixedPoseRelativeDepthFactor> Select(const std::vector<int>& rows) const;

 private:
  RelativeRows rows_;
  Pose T_j_i_;
  // R_ji π⁻¹(p_k) per column, and t_ji.
  Eigen::Matrix3Xd directions_;
  Eigen::Vector3d t_j_i_;
};

// The relative depth factors of many pixels p_k of frame i in frame j as one residual block,
// poses variable (GBA, marginalization): row k is RelativeDepthWeightFactor's residual at p_k
// and its Jacobians, computed from the pixel's cached bases and ray and frame j's interleaved
// bases. Blocks: T_cam_world of i [7], of j [7], w_i [N_i], w_j [N_j]. Rows switch off and
// evaluation fails as FixedPoseRelativeDepthFactor's do; with a loss it is applied per row.
class RelativeDepthPairFactor : public ceres::CostFunction {
 public:
  using RowStatus = FixedPoseRelativeDepthFactor::RowStatus;

  // As FixedPoseRelativeDepthFactor's constructor, without the relative pose.
  RelativeDepthPairFactor(Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> bases_i,
                          Eigen::Matrix3Xd rays_i, const BasisDepth* basis_depth_j,
                          std::shared_ptr<const InterleavedBases> bases_j, const PinholeCamera& camera,
                          const DepthFactorOptions& options = {}, std::shared_ptr<const ceres::LossFunction> loss = nullptr);
  explicit RelativeDepthPairFactor(RelativeRows rows);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  // Row k alone, without the loss; `row_jacobians` (4 rows, each may be null) may be null.
  RowStatus EvaluateRow(int k, double const* const* parameters, double* residual, double** row_jacobians) const;
  std::unique_ptr<RelativeDepthPairFactor> Select(const std::vector<int>& rows) const;

 private:
  RelativeRows rows_;
};

}  // namespace bbc
