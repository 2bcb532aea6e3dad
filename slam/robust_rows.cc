#include "slam/robust_rows.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace bbc {

double RobustWeight(const ceres::LossFunction& loss, double squared_norm, double* rho) {
  double values[3];
  loss.Evaluate(squared_norm, values);
  if (rho) *rho = values[0];
  return std::max(values[1], 0.0);
}

void ApplyRobustLossPerRow(const ceres::LossFunction& loss, int rows, const std::vector<int32_t>& block_sizes, double* residuals,
                           double** jacobians) {
  for (int k = 0; k < rows; ++k) {
    const double r = residuals[k];
    double rho[3];
    loss.Evaluate(r * r, rho);
    const double robust = std::copysign(std::sqrt(std::max(rho[0], 0.0)), r);
    residuals[k] = robust;
    if (!jacobians) continue;
    const double scale = robust != 0 ? rho[1] * r / robust : std::sqrt(std::max(rho[1], 0.0));
    for (size_t b = 0; b < block_sizes.size(); ++b) {
      if (!jacobians[b]) continue;
      double* row = jacobians[b] + static_cast<ptrdiff_t>(k) * block_sizes[b];
      for (int c = 0; c < block_sizes[b]; ++c) row[c] *= scale;
    }
  }
}

}  // namespace bbc
