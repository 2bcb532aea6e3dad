#pragma once

// Numeric checks of analytic Jacobians of ceres::CostFunctions, shared by the SLAM tests (in the
// spirit of Ceres's GradientChecker, with the tangent space of a manifold as Ceres forms it:
// the ambient Jacobian times the manifold's PlusJacobian).

#include <Eigen/Core>
#include <ceres/ceres.h>
#include <string>
#include <vector>

namespace bbc::testing_support {

using Blocks = std::vector<Eigen::VectorXd>;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The residuals of f at the blocks, and its ambient Jacobians when asked.
Eigen::VectorXd Evaluate(const ceres::CostFunction& f, const Blocks& blocks,
                         std::vector<Eigen::MatrixXd>* jacobians = nullptr);
// Central differences of f on every ambient parameter.
std::vector<Eigen::MatrixXd> NumericJacobians(const ceres::CostFunction& f, Blocks blocks, double h = 1e-6);
// Central differences of r(x ⊞ δ) in δ (a null manifold is Euclidean), and the analytic
// ambient Jacobians times the manifolds' PlusJacobian.
void TangentJacobians(const ceres::CostFunction& f, const Blocks& blocks, const std::vector<const ceres::Manifold*>& manifolds,
                      std::vector<Eigen::MatrixXd>* analytic, std::vector<Eigen::MatrixXd>* numeric, double h = 1e-6);
// Fails (gtest) unless every block's Jacobians agree to `tolerance` relative to
// max(1, max |numeric|).
void ExpectJacobiansNear(const std::vector<Eigen::MatrixXd>& analytic, const std::vector<Eigen::MatrixXd>& numeric,
                         double tolerance, const std::string& name);
// The ambient Jacobians against central differences, and, unless `manifolds` is empty (one per
// block, null = Euclidean), the tangent-space ones too.
void ExpectJacobiansMatchNumeric(const ceres::CostFunction& f, const Blocks& blocks,
                                 const std::vector<const ceres::Manifold*>& manifolds, const std::string& name,
                                 double tolerance = 1e-6);

}  // namespace bbc::testing_support
