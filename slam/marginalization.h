#pragma once

// The Schur-complement maths of marginalization, apart from the estimator (docs/design.md,
// "The SLAM maths"; the paper's §4, "Weight Marginalization", which gives no equation): the
// dense tangent-space system of the factors touching the leaving blocks → the marginal prior
// ½ |r₀ + J₀ (x ⊟ x₀)|² on the kept blocks, and its factor.
// DepthWeightOptimizer::MarginalizeOldest (slam/marginalizer.cc) builds the system; which
// factors and blocks it takes (more than the paper's relative and prior weight factors):
// docs/design.md, "SLAM side".

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <map>
#include <vector>

#include "slam/pose_manifold.h"

namespace bbc {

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

// The dense tangent-space system H = Σ JᵀJ, b = Σ Jᵀr that Marginalize takes, accumulated from
// the factors touching the leaving blocks. Blocks are added first (the marginalized ones
// before the kept ones), each with its tangent size; a pose block's ambient Jacobian columns
// are mapped into its tangent space by PoseManifold's PlusJacobian at the block's value when
// it was added. Then terms: residual rows with the ambient Jacobians of their blocks, blocks
// not in the system being constants, each scaled by the caller (a robust term by √ρ′, the
// rule of slam/robust_rows.h).
class TangentSystem {
 public:
  using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  // False (and nothing added) when `block` is in already.
  bool AddBlock(double* block, int tangent_size, bool pose);
  bool Has(const double* block) const { return layout_.count(block) > 0; }
  int size() const { return size_; }

  // H += s² JᵀJ, b += s² Jᵀr for the rows r and the ambient Jacobians J[k] (r.size() rows) of
  // `blocks`.
  void AddTerm(const std::vector<double*>& blocks, const Eigen::VectorXd& r, const std::vector<RowMajorMatrix>& J,
               double scale);
  // Row by row: BeginRows(blocks, most rows), AddRow per row (its ambient Jacobian rows, one
  // per block, `sizes` long, row and Jacobian scaled by `scale`), EndRows; the same sums as
  // AddTerm without the buffers of a term.
  // BeginRows returns false when no block of `blocks` is in the system (skip the rows).
  bool BeginRows(const std::vector<double*>& blocks, int max_rows);
  void AddRow(double residual, double const* const* row_jacobians, const std::vector<int32_t>& sizes, double scale = 1.0);
  void EndRows();

  const Eigen::MatrixXd& H() const { return H_; }
  const Eigen::VectorXd& b() const { return b_; }

 private:
  struct Slot {
    int offset, tangent;
    bool pose;
    Eigen::Matrix<double, kPoseSize, kPoseTangentSize, Eigen::RowMajor> plus_jacobian;
  };
  struct Span {
    int offset, column, size;
  };
  // The spans of the blocks of `blocks` in the system, in order, and each block's slot (null
  // for a constant); returns the number of columns.
  int MakeSpans(const std::vector<double*>& blocks);
  // H += JcᵀJc, b += Jcᵀ rs over the first `rows` rows.
  void Accumulate(int rows);

  std::map<const double*, Slot> layout_;
  int size_ = 0;
  Eigen::MatrixXd H_;
  Eigen::VectorXd b_;
  std::vector<Span> spans_;
  std::vector<const Slot*> slots_;
  RowMajorMatrix Jc_;
  Eigen::VectorXd rs_, bc_;
  Eigen::MatrixXd Hc_;
  int rows_ = 0;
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
