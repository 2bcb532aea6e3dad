#pragma once

// Numeric checks of analytic Jacobians of ceres::CostFunctions, shared by the SLAM tests: Ceres's
// GradientChecker computes the numeric Jacobians (Ridders, starting within one pixel) and the
// tangent-space ones as Ceres forms them (the ambient Jacobian times the manifold's
// PlusJacobian); the tolerance rule is ours (ExpectJacobiansNear).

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
// GradientChecker's numeric Jacobians of f on every ambient parameter.
std::vector<Eigen::MatrixXd> NumericJacobians(const ceres::CostFunction& f, const Blocks& blocks);
// GradientChecker's tangent-space Jacobians (a null manifold is Euclidean): the analytic
// ambient ones times the manifolds' PlusJacobian, and the numeric ones of r(x ⊞ δ) in δ.
void TangentJacobians(const ceres::CostFunction& f, const Blocks& blocks, const std::vector<const ceres::Manifold*>& manifolds,
                      std::vector<Eigen::MatrixXd>* analytic, std::vector<Eigen::MatrixXd>* numeric);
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
