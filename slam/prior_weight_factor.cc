#include "slam/prior_weight_factor.h"

#include "common/check.h"

namespace bbc {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// ---- PriorWeightFactor ----

PriorWeightFactor::PriorWeightFactor(const Eigen::VectorXd& w_hat, const Eigen::MatrixXd& sqrt_information)
    : w_hat_(w_hat), sqrt_information_(sqrt_information) {
  BBC_CHECK(w_hat.size() > 0) << "PriorWeightFactor: empty prior";
  BBC_CHECK_EQ(sqrt_information.cols(), w_hat.size()) << "PriorWeightFactor: sqrt_information columns";
  BBC_CHECK(sqrt_information.rows() > 0) << "PriorWeightFactor: sqrt_information has no rows";
  BBC_CHECK(w_hat.allFinite() && sqrt_information.allFinite()) << "PriorWeightFactor: non-finite prior";
  set_num_residuals(static_cast<int>(sqrt_information.rows()));
  *mutable_parameter_block_sizes() = {static_cast<int32_t>(w_hat.size())};
}

PriorWeightFactor::PriorWeightFactor(const Eigen::VectorXd& w_hat, double sqrt_information)
    : PriorWeightFactor(w_hat, Eigen::MatrixXd(sqrt_information * Eigen::MatrixXd::Identity(w_hat.size(), w_hat.size()))) {}

bool PriorWeightFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::VectorXd> weights(parameters[0], w_hat_.size());
  Eigen::Map<Eigen::VectorXd>(residuals, num_residuals()) = sqrt_information_ * (w_hat_ - weights);
  if (jacobians && jacobians[0]) {
    Eigen::Map<RowMajorMatrix>(jacobians[0], num_residuals(), w_hat_.size()) = -sqrt_information_;
  }
  return true;
}

}  // namespace bbc
