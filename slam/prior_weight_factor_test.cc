// PriorWeightFactor (slam/prior_weight_factor.h): the residual S (ŵ − w) and its Jacobian
// against central differences, the scalar form, and the contract on S's columns.

#include "slam/prior_weight_factor.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <vector>

#include "slam/factors_test_support.h"
#include "tests/support/jacobians.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using namespace factors_test_support;
using namespace testing_support;

TEST(PriorWeightFactor, ResidualAndJacobian) {
  std::mt19937_64 rng(10);
  const Eigen::VectorXd w_hat = RandomVector(rng, 4, 1.0), w = RandomVector(rng, 4, 1.0);
  const Eigen::MatrixXd S = RandomVector(rng, 16, 1.0).reshaped(4, 4);
  const PriorWeightFactor factor(w_hat, S);
  std::vector<Eigen::MatrixXd> J;
  EXPECT_TRUE(Evaluate(factor, {w}, &J).isApprox(S * (w_hat - w), 1e-14));
  EXPECT_TRUE(J[0].isApprox(-S, 1e-14));
  ExpectJacobiansNear(J, NumericJacobians(factor, {w}), 1e-8, "prior");
  const PriorWeightFactor scalar(w_hat, 3.0);
  EXPECT_TRUE(Evaluate(scalar, {w}).isApprox(3.0 * (w_hat - w), 1e-14));
  EXPECT_TRUE(ThrowsErrorWith([&] { PriorWeightFactor(w_hat, Eigen::MatrixXd::Identity(4, 3)); },
                              "PriorWeightFactor: sqrt_information columns"));
}

}  // namespace
}  // namespace bbc
