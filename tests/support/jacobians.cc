#include "tests/support/jacobians.h"

#include <gtest/gtest.h>

#include <algorithm>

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

// Central differences of f on every ambient parameter.
std::vector<Eigen::MatrixXd> NumericJacobians(const ceres::CostFunction& f, Blocks blocks, double h) {
  std::vector<Eigen::MatrixXd> J;
  for (size_t k = 0; k < blocks.size(); ++k) {
    J.emplace_back(f.num_residuals(), blocks[k].size());
    for (int i = 0; i < blocks[k].size(); ++i) {
      const double x = blocks[k][i];
      blocks[k][i] = x + h;
      const Eigen::VectorXd plus = Evaluate(f, blocks);
      blocks[k][i] = x - h;
      const Eigen::VectorXd minus = Evaluate(f, blocks);
      blocks[k][i] = x;
      J[k].col(i) = (plus - minus) / (2 * h);
    }
  }
  return J;
}

// Central differences of r(x ⊞ δ) in δ, with a null manifold meaning Euclidean; and the
// analytic ambient Jacobians times the manifolds' PlusJacobian (what Ceres forms).
void TangentJacobians(const ceres::CostFunction& f, const Blocks& blocks, const std::vector<const ceres::Manifold*>& manifolds,
                      std::vector<Eigen::MatrixXd>* analytic, std::vector<Eigen::MatrixXd>* numeric, double h) {
  std::vector<Eigen::MatrixXd> ambient;
  Evaluate(f, blocks, &ambient);
  analytic->clear();
  numeric->clear();
  for (size_t k = 0; k < blocks.size(); ++k) {
    const ceres::Manifold* m = manifolds[k];
    const int tangent = m ? m->TangentSize() : static_cast<int>(blocks[k].size());
    RowMajorMatrix plus_jacobian = RowMajorMatrix::Identity(blocks[k].size(), tangent);
    if (m) {
      EXPECT_TRUE(m->PlusJacobian(blocks[k].data(), plus_jacobian.data()));
    }
    analytic->push_back(ambient[k] * plus_jacobian);
    Eigen::MatrixXd J(f.num_residuals(), tangent);
    for (int i = 0; i < tangent; ++i) {
      Blocks moved = blocks;
      Eigen::VectorXd r[2];
      for (int s = 0; s < 2; ++s) {
        Eigen::VectorXd delta = Eigen::VectorXd::Zero(tangent);
        delta[i] = s == 0 ? h : -h;
        if (m) {
          EXPECT_TRUE(m->Plus(blocks[k].data(), delta.data(), moved[k].data()));
        } else {
          moved[k] = blocks[k] + delta;
        }
        r[s] = Evaluate(f, moved);
      }
      J.col(i) = (r[0] - r[1]) / (2 * h);
    }
    numeric->push_back(J);
  }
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
  std::vector<Eigen::MatrixXd> analytic;
  Evaluate(f, blocks, &analytic);
  ExpectJacobiansNear(analytic, NumericJacobians(f, blocks), tolerance, name + " (ambient)");
  if (manifolds.empty()) return;
  std::vector<Eigen::MatrixXd> tangent_analytic, tangent_numeric;
  TangentJacobians(f, blocks, manifolds, &tangent_analytic, &tangent_numeric);
  ExpectJacobiansNear(tangent_analytic, tangent_numeric, tolerance, name + " (tangent)");
}

}  // namespace bbc::testing_support
