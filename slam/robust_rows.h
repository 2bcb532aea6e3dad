#pragma once

// The robust loss applied row by row to a factor of many residual rows (the LBA and GBA pair
// factors, docs/design.md, "The SLAM maths"), so that each row is robust on its own.

#include <ceres/loss_function.h>

#include <cstdint>
#include <vector>

namespace bbc {

// Applies `loss` to each of `rows` whitened residuals in place as r̃ = sign(r) √ρ(r²), so that
// ½ Σ r̃² = ½ Σ ρ(r²), scaling the row-major Jacobian rows (blocks of `block_sizes` columns,
// null blocks skipped) by dr̃/dr = ρ'(r²) r / r̃.
void ApplyRobustLossPerRow(const ceres::LossFunction& loss, int rows, const std::vector<int32_t>& block_sizes,
                           double* residuals, double** jacobians);

}  // namespace bbc
