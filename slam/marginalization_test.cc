// The marginalization (slam/marginalization.h; docs/design.md, "The SLAM maths"): TangentSystem's
// normal equations in the tangent spaces (and the robust rule of slam/robust_rows.h), the Schur
// complement's factorization and its rank clamping, a linear problem whose reduced solve equals
// the joint one, and MarginalPriorFactor's Jacobians and minimum on the manifold.

#include "slam/marginalization.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "common/pose.h"
#include "slam/factors_test_support.h"
#include "slam/pose_manifold.h"
#include "slam/prior_weight_factor.h"
#include "slam/robust_rows.h"
#include "tests/support/jacobians.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using namespace factors_test_support;
using namespace testing_support;

// Random tangent system H = JᵀJ, b = Jᵀr from `rows` residuals on `n` variables.
void RandomSystem(std::mt19937_64& rng, int rows, int n, Eigen::MatrixXd* H, Eigen::VectorXd* b) {
  const Eigen::MatrixXd J = RandomVector(rng, rows * n, 1.0).reshaped(rows, n);
  const Eigen::VectorXd r = RandomVector(rng, rows, 1.0);
  *H = J.transpose() * J;
  *b = J.transpose() * r;
}

PriorBlock Euclidean(const Eigen::VectorXd& x0) { return {PriorBlock::Kind::kEuclidean, x0}; }

// TangentSystem (slam/marginalization.h): H = Σ JᵀJ, b = Σ Jᵀr in the blocks' tangent spaces
// (a pose's ambient columns through PlusJacobian), constants skipped, the row-by-row path
// equal to the term path; and the one robust rule (slam/robust_rows.h) is ρ′.
TEST(TangentSystem, AccumulatesTangentNormalEquationsAndTheRobustWeightIsRhoPrime) {
  std::mt19937_64 rng(21);
  Eigen::VectorXd pose(kPoseSize), weights = RandomVector(rng, 3, 1.0), constant = RandomVector(rng, 2, 1.0);
  PoseToBlock(Pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())), Eigen::Vector3d(0.1, -0.2, 0.3)),
              pose.data());
  const std::vector<double*> blocks = {pose.data(), constant.data(), weights.data()};
  const int rows = 5;
  std::vector<RowMajorMatrix> J = {RandomVector(rng, rows * kPoseSize, 1.0).reshaped<Eigen::RowMajor>(rows, kPoseSize),
                                   RandomVector(rng, rows * 2, 1.0).reshaped<Eigen::RowMajor>(rows, 2),
                                   RandomVector(rng, rows * 3, 1.0).reshaped<Eigen::RowMajor>(rows, 3)};
  const Eigen::VectorXd r = RandomVector(rng, rows, 1.0);
  const double scale = 0.7;
  TangentSystem terms, by_rows;
  for (TangentSystem* s : {&terms, &by_rows}) {
    ASSERT_TRUE(s->AddBlock(weights.data(), 3, false));
    ASSERT_TRUE(s->AddBlock(pose.data(), kPoseTangentSize, true));
    EXPECT_FALSE(s->AddBlock(pose.data(), kPoseTangentSize, true));  // once
  }
  EXPECT_EQ(terms.size(), 3 + kPoseTangentSize);
  terms.AddTerm(blocks, r, J, scale);
  ASSERT_TRUE(by_rows.BeginRows(blocks, rows));
  const std::vector<int32_t> sizes = {kPoseSize, 2, 3};
  for (int k = 0; k < rows; ++k) {
    const double* row_jacobians[3] = {J[0].row(k).data(), J[1].row(k).data(), J[2].row(k).data()};
    by_rows.AddRow(r[k], row_jacobians, sizes, scale);
  }
  by_rows.EndRows();
  // The expected system: columns weights (3) then the pose's tangent (6).
  RowMajorMatrix plus(kPoseSize, kPoseTangentSize);
  ASSERT_TRUE(PoseManifold().PlusJacobian(pose.data(), plus.data()));
  Eigen::MatrixXd Jt(rows, 3 + kPoseTangentSize);
  Jt << J[2], J[0] * plus;
  const Eigen::MatrixXd H = scale * scale * Jt.transpose() * Jt;
  const Eigen::VectorXd b = scale * scale * Jt.transpose() * r;
  EXPECT_LT((terms.H() - H).norm(), 1e-12 * H.norm());
  EXPECT_LT((terms.b() - b).norm(), 1e-12 * b.norm());
  EXPECT_LT((by_rows.H() - H).norm(), 1e-12 * H.norm());
  EXPECT_LT((by_rows.b() - b).norm(), 1e-12 * b.norm());
  TangentSystem none;
  none.AddBlock(weights.data(), 3, false);
  EXPECT_FALSE(none.BeginRows({constant.data()}, rows));  // only constants: nothing to add
  const ceres::HuberLoss huber(1.0);
  double rho = 0;
  EXPECT_DOUBLE_EQ(RobustWeight(huber, 0.25, &rho), 1.0);  // quadratic part
  EXPECT_DOUBLE_EQ(rho, 0.25);
  EXPECT_DOUBLE_EQ(RobustWeight(huber, 4.0), 0.5);          // ρ′ = δ / |r|
}

TEST(Marginalize, FactorsTheSchurComplement) {
  std::mt19937_64 rng(11);
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
  RandomSystem(rng, 30, 12, &H, &b);
  const int m = 5;
  const MarginalPrior prior = Marginalize(H, b, m, {Euclidean(Eigen::VectorXd::Zero(3)), Euclidean(Eigen::VectorXd::Zero(4))});
  const Eigen::MatrixXd H_mm_inv = H.topLeftCorner(m, m).inverse();
  const Eigen::MatrixXd H_star = H.bottomRightCorner(7, 7) - H.bottomLeftCorner(7, m) * H_mm_inv * H.topRightCorner(m, 7);
  const Eigen::VectorXd b_star = b.tail(7) - H.bottomLeftCorner(7, m) * H_mm_inv * b.head(m);
  ASSERT_EQ(prior.J0.rows(), 7);
  ASSERT_EQ(prior.J0.cols(), 7);
  EXPECT_TRUE((prior.J0.transpose() * prior.J0).isApprox(H_star, 1e-10));
  EXPECT_TRUE((prior.J0.transpose() * prior.r0).isApprox(b_star, 1e-10));
  EXPECT_EQ(prior.tangent_size(), 7);
}

TEST(Marginalize, RankDeficiencyIsClamped) {
  std::mt19937_64 rng(12);
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
  // 9 residuals on 12 variables: H has rank 9, so H* (7×7 after marginalizing 5) rank 4.
  RandomSystem(rng, 9, 12, &H, &b);
  MarginalPrior prior = Marginalize(H, b, 5, {Euclidean(Eigen::VectorXd::Zero(7))});
  EXPECT_EQ(prior.J0.rows(), 4);
  const Eigen::MatrixXd H_mm_inv = H.topLeftCorner(5, 5).inverse();
  const Eigen::MatrixXd H_star = H.bottomRightCorner(7, 7) - H.bottomLeftCorner(7, 5) * H_mm_inv * H.topRightCorner(5, 7);
  EXPECT_LE((prior.J0.transpose() * prior.J0 - H_star).cwiseAbs().maxCoeff(), 1e-9);
  const Eigen::VectorXd b_star = b.tail(7) - H.bottomLeftCorner(7, 5) * H_mm_inv * b.head(5);
  EXPECT_LE((prior.J0.transpose() * prior.r0 - b_star).cwiseAbs().maxCoeff(), 1e-9);
  // A marginalized variable nothing observes: H_mm is singular, the pseudo-inverse drops it.
  RandomSystem(rng, 30, 12, &H, &b);
  H.row(0).setZero();
  H.col(0).setZero();
  b[0] = 0;
  prior = Marginalize(H, b, 5, {Euclidean(Eigen::VectorXd::Zero(7))});
  EXPECT_TRUE(prior.J0.allFinite() && prior.r0.allFinite());
  const Eigen::MatrixXd H_mm_inv1 = H.block(1, 1, 4, 4).inverse();
  const Eigen::MatrixXd H_star1 = H.bottomRightCorner(7, 7) - H.block(5, 1, 7, 4) * H_mm_inv1 * H.block(1, 5, 4, 7);
  EXPECT_TRUE((prior.J0.transpose() * prior.J0).isApprox(H_star1, 1e-9));
  // An indefinite H* (as rounding can leave one): Cholesky and LDLᵀ refuse it, the
  // eigen-decomposition keeps the positive direction only.
  Eigen::MatrixXd indefinite = Eigen::Vector3d(2.0, 3.0, -1.0).asDiagonal();
  prior = Marginalize(indefinite, Eigen::Vector3d(1.0, 6.0, 0.0), 1, {Euclidean(Eigen::VectorXd::Zero(2))});
  ASSERT_EQ(prior.J0.rows(), 1);
  EXPECT_TRUE((prior.J0.transpose() * prior.J0).isApprox(Eigen::Vector2d(3.0, 0.0).asDiagonal().toDenseMatrix(), 1e-12));
  EXPECT_TRUE((prior.J0.transpose() * prior.r0).isApprox(Eigen::Vector2d(6.0, 0.0), 1e-12));
  // Everything marginalized but nothing observed on the kept part: rank 0, no factor.
  EXPECT_EQ(Marginalize(Eigen::MatrixXd::Zero(4, 4), Eigen::VectorXd::Zero(4), 2, {Euclidean(Eigen::VectorXd::Zero(2))}).J0.rows(), 0);
  EXPECT_TRUE(ThrowsErrorWith(
      [&] {
        MarginalPriorFactor(Marginalize(Eigen::MatrixXd::Zero(4, 4), Eigen::VectorXd::Zero(4), 2,
                                        {Euclidean(Eigen::VectorXd::Zero(2))}));
      },
      "MarginalPriorFactor: the prior has rank 0"));
  EXPECT_TRUE(ThrowsErrorWith([&] { Marginalize(H, b, 5, {Euclidean(Eigen::VectorXd::Zero(6))}); },
                              "Marginalize: the kept blocks' tangent sizes and the kept rows of H"));
}

// r = A_1 x_1 + A_2 x_2 − c: a linear two-block residual like a linearized relative factor.
class LinearFactor : public ceres::CostFunction {
 public:
  LinearFactor(Eigen::MatrixXd A1, Eigen::MatrixXd A2, Eigen::VectorXd c) : A1_(A1), A2_(A2), c_(c) {
    set_num_residuals(static_cast<int>(c.size()));
    *mutable_parameter_block_sizes() = {static_cast<int32_t>(A1.cols()), static_cast<int32_t>(A2.cols())};
  }
  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd>(residuals, c_.size()) =
        A1_ * Eigen::Map<const Eigen::VectorXd>(p[0], A1_.cols()) + A2_ * Eigen::Map<const Eigen::VectorXd>(p[1], A2_.cols()) - c_;
    if (jacobians && jacobians[0]) Eigen::Map<RowMajorMatrix>(jacobians[0], c_.size(), A1_.cols()) = A1_;
    if (jacobians && jacobians[1]) Eigen::Map<RowMajorMatrix>(jacobians[1], c_.size(), A2_.cols()) = A2_;
    return true;
  }

 private:
  Eigen::MatrixXd A1_, A2_;
  Eigen::VectorXd c_;
};

void SolveTightly(ceres::Problem* problem) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
}

TEST(Marginalize, LinearProblemReducedSolveEqualsJointSolve) {
  std::mt19937_64 rng(13);
  const int n = 4;
  const auto random_matrix = [&](int r, int c) { return Eigen::MatrixXd(RandomVector(rng, r * c, 1.0).reshaped(r, c)); };
  PriorWeightFactor prior_1(RandomVector(rng, n, 1.0), random_matrix(n, n) + 3 * Eigen::MatrixXd::Identity(n, n));
  LinearFactor link_12(random_matrix(6, n), random_matrix(6, n), RandomVector(rng, 6, 1.0));
  LinearFactor link_23(random_matrix(6, n), random_matrix(6, n), RandomVector(rng, 6, 1.0));
  PriorWeightFactor prior_3(RandomVector(rng, n, 1.0), 2.0);
  // Ceres does not own the factors here.
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;

  // Joint solve.
  Eigen::VectorXd w1 = Eigen::VectorXd::Zero(n), w2 = Eigen::VectorXd::Zero(n), w3 = Eigen::VectorXd::Zero(n);
  {
    ceres::Problem problem(problem_options);
    problem.AddResidualBlock(&prior_1, nullptr, w1.data());
    problem.AddResidualBlock(&link_12, nullptr, w1.data(), w2.data());
    problem.AddResidualBlock(&link_23, nullptr, w2.data(), w3.data());
    problem.AddResidualBlock(&prior_3, nullptr, w3.data());
    SolveTightly(&problem);
  }

  // Marginalize w1 at an arbitrary linearization point: the factors touching it, stacked.
  const Eigen::VectorXd x0_1 = RandomVector(rng, n, 1.0), x0_2 = RandomVector(rng, n, 1.0);
  std::vector<Eigen::MatrixXd> J_prior, J_link;
  const Eigen::VectorXd r_prior = Evaluate(prior_1, {x0_1}, &J_prior);
  const Eigen::VectorXd r_link = Evaluate(link_12, {x0_1, x0_2}, &J_link);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n + 6, 2 * n);
  J.topLeftCorner(n, n) = J_prior[0];
  J.bottomLeftCorner(6, n) = J_link[0];
  J.bottomRightCorner(6, n) = J_link[1];
  Eigen::VectorXd r(n + 6);
  r << r_prior, r_link;
  MarginalPriorFactor marginal(Marginalize(J.transpose() * J, J.transpose() * r, n, {Euclidean(x0_2)}));

  Eigen::VectorXd v2 = Eigen::VectorXd::Zero(n), v3 = Eigen::VectorXd::Zero(n);
  {
    ceres::Problem problem(problem_options);
    problem.AddResidualBlock(&marginal, nullptr, v2.data());
    problem.AddResidualBlock(&link_23, nullptr, v2.data(), v3.data());
    problem.AddResidualBlock(&prior_3, nullptr, v3.data());
    SolveTightly(&problem);
  }
  EXPECT_LE((v2 - w2).cwiseAbs().maxCoeff(), 1e-8) << "joint " << w2.transpose() << "\nreduced " << v2.transpose();
  EXPECT_LE((v3 - w3).cwiseAbs().maxCoeff(), 1e-8) << "joint " << w3.transpose() << "\nreduced " << v3.transpose();

  // The same from the dense normal equations of the joint problem.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3 * n + 12, 3 * n);
  Eigen::VectorXd y(3 * n + 12);
  const Blocks zero = {Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n)};
  std::vector<Eigen::MatrixXd> Jp1, J12, J23, Jp3;
  const Eigen::VectorXd rp1 = Evaluate(prior_1, {zero[0]}, &Jp1), r12 = Evaluate(link_12, zero, &J12);
  const Eigen::VectorXd r23 = Evaluate(link_23, zero, &J23), rp3 = Evaluate(prior_3, {zero[0]}, &Jp3);
  A.block(0, 0, n, n) = Jp1[0];
  A.block(n, 0, 6, n) = J12[0];
  A.block(n, n, 6, n) = J12[1];
  A.block(n + 6, n, 6, n) = J23[0];
  A.block(n + 6, 2 * n, 6, n) = J23[1];
  A.block(n + 12, 2 * n, n, n) = Jp3[0];
  y << rp1, r12, r23, rp3;
  const Eigen::VectorXd x = (A.transpose() * A).ldlt().solve(-A.transpose() * y);
  EXPECT_LE((x.segment(n, n) - w2).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LE((x.tail(n) - w3).cwiseAbs().maxCoeff(), 1e-8);
}

// A prior on a pose and a weight block with random full-rank J₀.
MarginalPrior PosePrior(std::mt19937_64& rng, const Eigen::VectorXd& pose_x0, const Eigen::VectorXd& weights_x0) {
  MarginalPrior prior;
  prior.blocks = {{PriorBlock::Kind::kPose, pose_x0}, Euclidean(weights_x0)};
  prior.J0 = Eigen::MatrixXd(RandomVector(rng, 100, 1.0).reshaped(10, 10)) + 4 * Eigen::MatrixXd::Identity(10, 10);
  prior.r0 = RandomVector(rng, 10, 1.0);
  return prior;
}

TEST(MarginalPriorFactor, JacobiansMatchNumericAndGiveJ0InTangentSpace) {
  std::mt19937_64 rng(14);
  const PoseManifold pose_manifold;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd pose_x0 = PoseBlock(RandomPose(rng, 3.0, 1.0)), weights_x0 = RandomWeights(rng);
    const MarginalPriorFactor factor(PosePrior(rng, pose_x0, weights_x0));
    EXPECT_EQ(factor.parameter_block_sizes(), (std::vector<int32_t>{7, 4}));
    // At x₀: r = r₀ and the tangent Jacobian is J₀.
    std::vector<Eigen::MatrixXd> analytic, numeric;
    EXPECT_TRUE(Evaluate(factor, {pose_x0, weights_x0}).isApprox(factor.prior().r0, 1e-12));
    TangentJacobians(factor, {pose_x0, weights_x0}, {&pose_manifold, nullptr}, &analytic, &numeric);
    EXPECT_TRUE(analytic[0].isApprox(factor.prior().J0.leftCols(6), 1e-10));
    EXPECT_TRUE(analytic[1].isApprox(factor.prior().J0.rightCols(4), 1e-12));
    // Away from x₀ (on and off the unit sphere).
    Eigen::VectorXd pose(kPoseSize);
    const Eigen::VectorXd delta = RandomVector(rng, 6, 0.5);
    pose_manifold.Plus(pose_x0.data(), delta.data(), pose.data());
    if (trial % 2) pose.tail<4>() *= 1.1;
    ExpectJacobiansMatchNumeric(factor, {pose, RandomWeights(rng)}, {&pose_manifold, nullptr},
                                     "marginal prior trial " + std::to_string(trial));
  }
}

TEST(MarginalPriorFactor, CeresReachesThePriorMinimumOnTheManifold) {
  std::mt19937_64 rng(15);
  const Eigen::VectorXd pose_x0 = PoseBlock(RandomPose(rng, 2.0, 1.0)), weights_x0 = RandomWeights(rng);
  MarginalPrior prior = PosePrior(rng, pose_x0, weights_x0);
  // Put the minimum at x₀ ⊞ δ*: r₀ = −J₀ δ*.
  const Eigen::VectorXd delta_star = RandomVector(rng, 10, 0.3);
  prior.r0 = -prior.J0 * delta_star;
  auto* factor = new MarginalPriorFactor(prior);
  Eigen::VectorXd pose = pose_x0, weights = weights_x0;
  ceres::Problem problem;
  problem.AddResidualBlock(factor, nullptr, pose.data(), weights.data());
  problem.SetManifold(pose.data(), new PoseManifold);
  SolveTightly(&problem);
  EXPECT_LE((PoseMinus(pose.data(), pose_x0.data()) - delta_star.head(6)).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LE((weights - weights_x0 - delta_star.tail(4)).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_NEAR(pose.tail<4>().norm(), 1.0, 1e-12);
}

}  // namespace
}  // namespace bbc
