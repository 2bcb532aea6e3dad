#pragma once

// The prior depth-weight factor (docs/design.md, "The SLAM maths"; the paper's Eq. (12)): a
// Gaussian prior on a keyframe's basis weights, the paper's ŵ − w whitened by the square-root
// information S.

#include <ceres/cost_function.h>

#include <Eigen/Core>

namespace bbc {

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

}  // namespace bbc
