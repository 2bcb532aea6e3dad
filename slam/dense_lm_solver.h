#pragma once

// Internal to bbc_slam (not installed): the dense Levenberg–Marquardt solver of LBA
// (lba_solver = "dense", the default; docs/design.md, "SLAM side"). LBA has few unknowns (the
// window's basis weights, window · N) and many residual rows (their counts in that section),
// where Ceres's per-block overhead dominated; this solver accumulates the normal equations
// straight from the factors into one dense system. It minimizes the cost Ceres would,
// ½ Σ ρ(r²) with the robust loss per row, so both reach the same minimum
// (slam/dense_lm_solver_test.cc; the LBA solvers side by side in
// slam/optimizer_test.cc).

#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "slam/factor_collection.h"

namespace bbc::optimizer_internal {

// The normal equations of factors whose variables are Euclidean blocks (LBA's weights), every
// other block constant: the robust loss applied per row by IRLS, the cost ½ Σ ρ(r²) as Ceres
// counts it. The buffers are sized once, so that a linearization allocates nothing.
class DenseNormalEquations {
 public:
  // `variables`: the variable blocks and their sizes, in the order of the unknowns. The factors
  // and the loss (nullptr: none; applied to the factors marked robust) must outlive this.
  DenseNormalEquations(const std::vector<Factor>& factors, const std::vector<std::pair<double*, int>>& variables,
                       const ceres::LossFunction* loss);

  int size() const { return size_; }
  int num_residual_blocks() const { return static_cast<int>(terms_.size()); }

  // At the current block values: the cost and, where H and g are given, H = Σ w JᵀJ and
  // g = Σ w Jᵀr with w = ρ'(r²) per robust row (1 otherwise), J over the variables. False
  // where a factor fails (an infeasible step) or gives a non-finite value.
  bool Linearize(double* cost, Eigen::MatrixXd* H, Eigen::VectorXd* g);

 private:
  struct Term {
    const Factor* factor = nullptr;
    std::vector<const double*> params;
    // Per block: the offset among the unknowns (−1: constant), its size, its Jacobian buffer.
    std::vector<int> offsets, sizes;
    std::vector<double*> jacobians;
    // Σ sizes of the variable blocks.
    int columns = 0;
  };

  const ceres::LossFunction* loss_;
  int size_ = 0;
  std::vector<Term> terms_;
  std::vector<double> residuals_, row_weights_, jacobians_, combined_, weighted_jacobian_, term_H_, term_g_;
};

struct DenseSolveResult {
  // The cost ½ Σ ρ(r²) before and after, as Ceres counts it.
  double initial_cost = 0.0, final_cost = 0.0;
  // Steps tried, accepted or not.
  int iterations = 0;
  // Ceres's words: "CONVERGENCE", "NO_CONVERGENCE" or "FAILURE" (the initial estimate could not
  // be evaluated; then usable is false), and why.
  std::string termination;
  bool usable = false;
  std::string message;
};

// Levenberg–Marquardt on the variable blocks of `factors` (every other block constant), the
// values read from and written to the blocks of `variables`: (H + λ diag(H)) δ = −g by LDLT
// on DenseNormalEquations, a step accepted where the cost falls by at least 1e-3 of the
// model's prediction, λ updated as by Nielsen; stops as Ceres does (relative cost decrease
// `function_tolerance`, and Ceres's default step 1e-8 relative and gradient 1e-10) or after
// `max_iterations` steps. `loss` (nullptr: none) is applied per row to the factors marked
// robust, by IRLS; a factor that fails to evaluate or is infeasible rejects the step. The
// blocks hold the last accepted estimate on return.
DenseSolveResult SolveDense(const std::vector<Factor>& factors, const std::vector<std::pair<double*, int>>& variables,
                            const ceres::LossFunction* loss, int max_iterations, double function_tolerance);

}  // namespace bbc::optimizer_internal
