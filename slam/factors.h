#pragma once

// The SLAM factors of docs/design.md, "The SLAM maths" as Ceres cost functions with analytic Jacobians, and the
// marginalization that turns the factors of a leaving block into a marginal prior.
//
// Jacobians are w.r.t. the ambient parameters (a pose block has 7, see pose_manifold.h);
// Ceres applies the manifold's PlusJacobian itself. A depth factor whose point is behind the
// camera, projects outside the image or lands on an unconfident pixel gives residual 0 and
// zero Jacobians (Valid() says so) rather than NaN. The factors keep a pointer to their
// BasisDepth, which must outlive them.

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "runtime/basis_depth.h"
#include "slam/pose_manifold.h"

namespace bbc {

// Most bases a depth factor supports (the evaluation keeps them on the stack).
inline constexpr int kMaxFactorBases = 64;

struct DepthFactorOptions {
  // Standard deviation of the depth residual, metres: r = (z − D) / sigma.
  double sigma = 0.05;
  // Pixels whose confidence is below this give no residual (0: every pixel).
  double min_confidence = 0.0;
  // Points closer than this along the optical axis (metres), or behind the camera, give no
  // residual; so does a relative factor's back-projected depth below it.
  double min_depth = 1e-3;
  // Relative factors only: a point whose bilinear cell in frame j spans a depth edge — the
  // largest of the cell's four corner depths D_j more than this times the smallest, or a
  // corner depth not positive — gives no residual: interpolating across an occlusion
  // boundary gives a depth of neither surface, which would pull the poses (0: no test).
  double max_cell_depth_ratio = 0.0;
  // Returns "" when valid, else e.g. "sigma = 0: must be > 0".
  std::string Validate() const;
};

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

// Applies `loss` to each of `rows` whitened residuals in place as r̃ = sign(r) √ρ(r²), so that
// ½ Σ r̃² = ½ Σ ρ(r²), scaling the row-major Jacobian rows (blocks of `block_sizes` columns,
// null blocks skipped) by dr̃/dr = ρ'(r²) r / r̃.
void ApplyRobustLossPerRow(const ceres::LossFunction& loss, int rows, const std::vector<int32_t>& block_sizes,
                           double* residuals, double** jacobians);

// Prior weight factor: r = S (ŵ − w) with S the square root information (M × N).
// One parameter block: w [N].
class PriorWeightFactor : public ceres::CostFunction {
 public:
  PriorWeightFactor(const Eigen::VectorXd& w_hat, const Eigen::MatrixXd& sqrt_information);
  // S = sqrt_information · I.
  PriorWeightFactor(const Eigen::VectorXd& w_hat, double sqrt_information);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::VectorXd w_hat_;
  Eigen::MatrixXd sqrt_information_;
};

// A kept parameter block of a marginal prior.
struct PriorBlock {
  enum class Kind { kEuclidean, kPose };
  // kPose: a 7-number pose block (tangent 6, ⊟ = PoseMinus); kEuclidean: any size, ⊟ = −.
  Kind kind = Kind::kEuclidean;
  // The linearization point x₀ (ambient).
  Eigen::VectorXd x0;

  int ambient_size() const { return static_cast<int>(x0.size()); }
  int tangent_size() const { return kind == Kind::kPose ? kPoseTangentSize : ambient_size(); }
};

// The linearized cost ½ |r₀ + J₀ (x ⊟ x₀)|² left on the kept blocks by marginalization.
struct MarginalPrior {
  // The kept blocks in the order of J₀'s columns (their tangent spaces, concatenated).
  std::vector<PriorBlock> blocks;
  // J₀ is rank × Σ tangent sizes, r₀ has rank rows.
  Eigen::MatrixXd J0;
  Eigen::VectorXd r0;

  int tangent_size() const;
};

struct MarginalizeOptions {
  // Eigenvalues of H_mm and H* at or below this count as zero (pseudo-inverse, rank of J₀).
  double min_eigenvalue = 1e-8;
  // H* is factored by Cholesky when that succeeds with a reciprocal condition number above
  // this, else by pivoted LDLᵀ (rank-revealing for a semidefinite H*), else by
  // eigen-decomposition.
  double min_cholesky_rcond = 1e-10;
};

// docs/design.md, "The SLAM maths": from the dense tangent-space system H = Σ JᵀJ, b = Σ Jᵀr of the factors touching
// the leaving blocks, linearized at x₀ and ordered marginalized first (`marginalized_size`
// rows), the Schur complement H* = H_rr − H_rm H_mm⁺ H_mr, b* = b_r − H_rm H_mm⁺ b_m (H_mm⁺ by
// eigen-decomposition with small or negative eigenvalues dropped), factored as J₀ = Lᵀ,
// r₀ = L⁻¹ b* (Cholesky H* = L Lᵀ) when H* is well-conditioned, else J₀ = D^½ Lᵀ P,
// r₀ = D^-½ L⁻¹ P b* over the pivots D of the pivoted LDLᵀ H* = Pᵀ L D Lᵀ P above the
// threshold (semidefinite H*), else (indefinite by rounding) J₀ = S^½ Vᵀ, r₀ = S^-½ Vᵀ b*
// over the eigenvalues S of H* above the threshold; each way
// J₀ᵀJ₀ = H* and J₀ᵀr₀ = b*. `kept` gives the kept blocks (their tangent sizes must sum to
// the remaining rows). Throws bbc::Error on inconsistent sizes.
MarginalPrior Marginalize(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, int marginalized_size,
                          const std::vector<PriorBlock>& kept, const MarginalizeOptions& options = {});

// Marginal prior factor: r = r₀ + J₀ (x ⊟ x₀), one parameter block per kept block (ambient
// sizes). The Jacobians are J₀ composed with the exact derivative of ⊟, so that Ceres's
// PlusJacobian gives J₀ in the tangent space at x₀. Throws bbc::Error when J₀ has no rows.
class MarginalPriorFactor : public ceres::CostFunction {
 public:
  explicit MarginalPriorFactor(MarginalPrior prior);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  const MarginalPrior& prior() const { return prior_; }

 private:
  MarginalPrior prior_;
};

}  // namespace bbc
