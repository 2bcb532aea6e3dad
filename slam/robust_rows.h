#pragma once

// The robust loss (docs/design.md, "The SLAM maths"): the one rule of the linearizations we
// form ourselves, and the loss applied row by row inside a factor of many residual rows (the
// LBA and GBA pair factors) for the Ceres problems, so that each row is robust on its own.

#include <ceres/loss_function.h>

#include <cstdint>
#include <vector>

namespace bbc {

// The one robust rule of our own linearizations — the dense LBA solver (slam/dense_lm_solver.h)
// and the marginalization (slam/marginalizer.cc): a robust term is weighted by
// ρ′(s) at its squared norm s (IRLS: H += ρ′ JᵀJ, b += ρ′ Jᵀr; its rows and Jacobians scaled by
// √ρ′), where a term is one row of a factor of many sample or point rows (the relative and the
// fixed-point depth factors: each row one sample or one map point) and the whole residual block
// of any other factor (as Ceres applies a loss to a block). Returns max(ρ′(s), 0), and ρ(s) in
// `rho` when given. The Ceres problems see the pair factors' rows through
// ApplyRobustLossPerRow, whose Gauss–Newton weight ρ′² r² / ρ is ρ′ wherever ρ is quadratic:
// with relative_gate ≤ huber_delta · relative_sigma (as shipped) every relative row linearized
// is there.
double RobustWeight(const ceres::LossFunction& loss, double squared_norm, double* rho = nullptr);

// Applies `loss` to each of `rows` whitened residuals in place as r̃ = sign(r) √ρ(r²), so that
// ½ Σ r̃² = ½ Σ ρ(r²), scaling the row-major Jacobian rows (blocks of `block_sizes` columns,
// null blocks skipped) by dr̃/dr = ρ'(r²) r / r̃.
void ApplyRobustLossPerRow(const ceres::LossFunction& loss, int rows, const std::vector<int32_t>& block_sizes,
                           double* residuals, double** jacobians);

}  // namespace bbc
