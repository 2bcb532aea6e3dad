#include "tests/support/jacobians.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include <ceres/gradient_checker.h>

namespace bbc::testing_support {

// The residuals of f at the blocks, and its ambient Jacobians when asked.
Eigen::VectorXd Evaluate(const ceres::CostFunction& f, const Blocks& blocks, std::vector<Eigen::MatrixXd>* jacobians) {
  std::vector<const double*> params;
  for (const Eigen::VectorXd& b : blocks) params.push_back(b.data());
  Eigen::VectorXd r(f.num_residuals());
  std::vector<RowMajorMatrix> J;
  std::vector<double*> J_ptrs;
  if (jacobians) {
    for (const Eigen::VectorXd& b : blocks) J.emplace_back(f.num_residuals(), b.size());
    for (RowMajorMatrix& m : J) J_ptrs.push_back(m.data());
  }
  EXPECT_TRUE(f.Evaluate(params.data(), r.data(), jacobians ? J_ptrs.data() : nullptr));
  if (jacobians) jacobians->assign(J.begin(), J.end());
  return r;
}

namespace {

// Ceres's GradientChecker at the blocks: the analytic Jacobians (ambient and, with manifolds,
// in the tangent spaces as Ceres forms them) beside Ridders' numeric ones. Its first step
// (1e-2 of the parameter by default) would span many pixels and so many bilinear kinks of the
// bases: it starts within one.
ceres::GradientChecker::ProbeResults Probe(const ceres::CostFunction& f, const Blocks& blocks,
                                           const std::vector<const ceres::Manifold*>& manifolds) {
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-5;
  const std::vector<const ceres::Manifold*> m = manifolds.empty() ? std::vector<const ceres::Manifold*>(blocks.size(), nullptr)
                                                                  : manifolds;
  const ceres::GradientChecker checker(&f, &m, options);
  std::vector<const double*> params;
  for (const Eigen::VectorXd& b : blocks) params.push_back(b.data());
  ceres::GradientChecker::ProbeResults results;
  // The tolerance is ours (ExpectJacobiansNear): a precision that never fails the probe.
  checker.Probe(params.data(), std::numeric_limits<double>::max(), &results);
  EXPECT_TRUE(results.return_value) << results.error_log;
  return results;
}

template <class Matrices>
std::vector<Eigen::MatrixXd> Dense(const Matrices& matrices) {
  return std::vector<Eigen::MatrixXd>(matrices.begin(), matrices.end());
}

}  // namespace

std::vector<Eigen::MatrixXd> NumericJacobians(const ceres::CostFunction& f, const Blocks& blocks) {
  return Dense(Probe(f, blocks, {}).numeric_jacobians);
}

void TangentJacobians(const ceres::CostFunction& f, const Blocks& blocks, const std::vector<const ceres::Manifold*>& manifolds,
                      std::vector<Eigen::MatrixXd>* analytic, std::vector<Eigen::MatrixXd>* numeric) {
  const ceres::GradientChecker::ProbeResults results = Probe(f, blocks, manifolds);
  *analytic = Dense(results.local_jacobians);
  *numeric = Dense(results.local_numeric_jacobians);
}

// Fails unless every block's Jacobians agree to `tolerance` relative to max(1, max |numeric|).
void ExpectJacobiansNear(const std::vector<Eigen::MatrixXd>& analytic, const std::vector<Eigen::MatrixXd>& numeric,
                         double tolerance, const std::string& name) {
  ASSERT_EQ(analytic.size(), numeric.size()) << name;
  for (size_t k = 0; k < analytic.size(); ++k) {
    ASSERT_EQ(analytic[k].rows(), numeric[k].rows()) << name << " block " << k;
    ASSERT_EQ(analytic[k].cols(), numeric[k].cols()) << name << " block " << k;
    ASSERT_TRUE(analytic[k].allFinite()) << name << " block " << k;
    const double scale = std::max(1.0, numeric[k].cwiseAbs().maxCoeff());
    EXPECT_LE((analytic[k] - numeric[k]).cwiseAbs().maxCoeff(), tolerance * scale)
        << name << " block " << k << "\nanalytic\n" << analytic[k] << "\nnumeric\n" << numeric[k];
  }
}

void ExpectJacobiansMatchNumeric(const ceres::CostFunction& f, const Blocks& blocks,
                                 const std::vector<const ceres::Manifold*>& manifolds, const std::string& name,
                                 double tolerance) {
  const ceres::GradientChecker::ProbeResults results = Probe(f, blocks, manifolds);
  ExpectJacobiansNear(Dense(results.jacobians), Dense(results.numeric_jacobians), tolerance, name + " (ambient)");
  if (manifolds.empty()) return;
  ExpectJacobiansNear(Dense(results.local_jacobians), Dense(results.local_numeric_jacobians), tolerance, name + " (tangent)");
}

}  // namespace bbc::testing_support
