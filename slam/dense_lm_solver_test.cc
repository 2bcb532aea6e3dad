// The dense Levenberg–Marquardt solver of LBA (slam/dense_lm_solver.h; docs/design.md, "SLAM
// side") against ceres::Solve on the same small problem, without a robust loss, with Huber's
// and with Cauchy's: both reach the same parameters and the same final cost ½ Σ ρ(r²). The
// problem mixes the solver's cases: three keyframes' weight blocks under multi-row sparse depth
// factors with outliers (FixedPointsDepthWeightFactor) and weight priors, four map points under
// reprojection factors from constant cameras and point priors, and single-row sparse depth
// factors that couple a point with a keyframe's weights (two variable blocks, one constant).

#include <gtest/gtest.h>

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "runtime/basis_depth.h"
#include "slam/dense_lm_solver.h"
#include "slam/factor_collection.h"
#include "slam/factors.h"
#include "slam/point_factors.h"
#include "slam/pose_manifold.h"

namespace bbc::optimizer_internal {
namespace {

constexpr int kWidth = 80, kHeight = 60;
constexpr int kKeyframes = 3, kPoints = 4, kRowsPerKeyframe = 20;
constexpr double kSigma = 0.05;

PinholeCamera MakeCamera() { return PinholeCamera(62.0, 62.0, 39.5, 29.5, kWidth, kHeight); }

// Bases 1, u/64, v/64: linear in the pixel and exact in float, so that their bilinear
// interpolant is the plane itself and the sparse depth factors are smooth (a kink at a cell
// edge could stop the two solvers at different points of it).
BasisDepth MakePlaneBases() {
  BasisDepth bd;
  for (int n = 0; n < 3; ++n) bd.bases.emplace_back(kHeight, kWidth, CV_32FC1);
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      bd.bases[0].at<float>(v, u) = 1.0f;
      bd.bases[1].at<float>(v, u) = static_cast<float>(u) / 64.0f;
      bd.bases[2].at<float>(v, u) = static_cast<float>(v) / 64.0f;
    }
  }
  return bd;
}

// The data of one problem, drawn once; the blocks are set to the start by Reset().
struct Scene {
  PinholeCamera camera = MakeCamera();
  BasisDepth bases = MakePlaneBases();
  std::vector<std::array<double, kPoseSize>> poses;
  // Per keyframe: the sparse depth rows (depths, bases as rows) and the start of its weights.
  std::vector<Eigen::VectorXd> depths;
  std::vector<RowMajorMatrix> row_bases;
  std::vector<Eigen::VectorXd> weights_start;
  std::vector<Eigen::Vector3d> points_start, point_priors;
  // observations[k][c]: point k seen by keyframe c.
  std::vector<std::vector<Eigen::Vector2d>> observations;

  // The blocks the solvers change.
  std::vector<Eigen::VectorXd> weights;
  std::vector<Eigen::Vector3d> points;

  void Reset() {
    weights = weights_start;
    points = points_start;
  }
  // Every variable block and its size: the weights, then the points.
  std::vector<std::pair<double*, int>> Variables() {
    std::vector<std::pair<double*, int>> variables;
    for (Eigen::VectorXd& w : weights) variables.emplace_back(w.data(), static_cast<int>(w.size()));
    for (Eigen::Vector3d& p : points) variables.emplace_back(p.data(), 3);
    return variables;
  }
  // The variables stacked in the order of Variables().
  Eigen::VectorXd Stacked() const {
    Eigen::VectorXd x(3 * kKeyframes + 3 * kPoints);
    for (int c = 0; c < kKeyframes; ++c) x.segment(3 * c, 3) = weights[c];
    for (int k = 0; k < kPoints; ++k) x.segment(3 * kKeyframes + 3 * k, 3) = points[k];
    return x;
  }
};

Scene MakeScene() {
  Scene s;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<Pose> T_cam_world;
  for (int c = 0; c < kKeyframes; ++c) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.05 * (c - 1), Eigen::Vector3d::UnitY()));
    const Eigen::Vector3d centre(0.3 * c, 0.05 * c, 0.0);
    T_cam_world.emplace_back(q, -(q * centre));
    s.poses.emplace_back();
    PoseToBlock(T_cam_world.back(), s.poses.back().data());
  }
  for (int c = 0; c < kKeyframes; ++c) {
    const Eigen::Vector3d w_true(2.0 + 0.2 * c, 0.3 - 0.1 * c, -0.2 + 0.15 * c);
    Eigen::VectorXd z(kRowsPerKeyframe);
    RowMajorMatrix B(kRowsPerKeyframe, 3);
    for (int k = 0; k < kRowsPerKeyframe; ++k) {
      B.row(k) << 1.0, (kWidth - 1) * uniform(rng) / 64.0, (kHeight - 1) * uniform(rng) / 64.0;
      // 2 cm noise; every seventh row an outlier of 0.5 m (10 σ), where the losses differ.
      z[k] = B.row(k).dot(w_true) + 0.02 * normal(rng) + (k % 7 == 3 ? 0.5 : 0.0);
    }
    s.depths.push_back(z);
    s.row_bases.push_back(B);
    s.weights_start.push_back(w_true + 0.05 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
  }
  for (int k = 0; k < kPoints; ++k) {
    const Eigen::Vector3d X(-0.2 + 0.25 * k, -0.2 + 0.12 * k, 2.0 + 0.3 * k);
    s.point_priors.push_back(X + 0.03 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    s.points_start.push_back(X + 0.05 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    s.observations.emplace_back();
    for (int c = 0; c < kKeyframes; ++c) {
      const Eigen::Vector2d noise(normal(rng), normal(rng));
      const Eigen::Vector2d pixel = s.camera.Project(T_cam_world[c] * X) + 0.5 * noise;
      EXPECT_TRUE(s.camera.Contains(pixel)) << "point " << k << " keyframe " << c;
      s.observations.back().push_back(pixel);
    }
  }
  s.Reset();
  return s;
}

// The problem's factors on the blocks of `s`. `per_row_loss`: FixedPointsDepthWeightFactor
// applies the loss itself (the Ceres path of LBA), else it gives plain rows marked robust (the
// dense path, which applies the loss per row).
std::vector<Factor> MakeFactors(Scene& s, const std::shared_ptr<const ceres::LossFunction>& per_row_loss) {
  std::vector<Factor> factors;
  DepthFactorOptions sparse;
  sparse.sigma = kSigma;
  for (int c = 0; c < kKeyframes; ++c) {
    Factor f;
    f.cost = std::make_unique<FixedPointsDepthWeightFactor>(s.depths[c], s.row_bases[c], kSigma, per_row_loss);
    f.robust = !per_row_loss;
    f.blocks = {s.weights[c].data()};
    factors.push_back(std::move(f));
    Factor prior;
    prior.cost = std::make_unique<PriorWeightFactor>(s.weights_start[c], 1.0);
    prior.blocks = {s.weights[c].data()};
    factors.push_back(std::move(prior));
  }
  for (int k = 0; k < kPoints; ++k) {
    for (int c = 0; c < kKeyframes; ++c) {
      Factor depth;
      depth.cost = std::make_unique<SparseDepthWeightFactor>(&s.bases, s.camera, sparse);
      depth.robust = true;
      depth.blocks = {s.poses[c].data(), s.points[k].data(), s.weights[c].data()};
      depth.feasible = PointInFront;
      factors.push_back(std::move(depth));
      Factor reprojection;
      reprojection.cost = std::make_unique<ReprojectionFactor>(s.camera, s.observations[k][c], 1.0);
      reprojection.blocks = {s.poses[c].data(), s.points[k].data()};
      reprojection.feasible = PointInFront;
      factors.push_back(std::move(reprojection));
    }
    Factor prior;
    prior.cost = std::make_unique<PointPriorFactor>(s.point_priors[k], 0.1);
    prior.blocks = {s.points[k].data()};
    factors.push_back(std::move(prior));
  }
  return factors;
}

struct Minimum {
  Eigen::VectorXd start, x;
  double initial_cost = 0.0, final_cost = 0.0;
};

// `loss` nullptr: none.
Minimum SolveWithDense(Scene& s, const ceres::LossFunction* loss) {
  s.Reset();
  const Eigen::VectorXd start = s.Stacked();
  const std::vector<Factor> factors = MakeFactors(s, nullptr);
  const std::vector<std::array<double, kPoseSize>> poses = s.poses;
  const DenseSolveResult result =
      SolveDense(factors, s.Variables(), loss, /*max_iterations=*/200, /*function_tolerance=*/1e-14);
  EXPECT_TRUE(result.usable) << result.message;
  EXPECT_EQ(result.termination, "CONVERGENCE") << result.message << " after " << result.iterations << " iterations";
  EXPECT_EQ(s.poses, poses) << "a constant block was written";
  return {start, s.Stacked(), result.initial_cost, result.final_cost};
}

// The same problem through ceres::Solve: the robust factors with the loss per row (the
// multi-row ones apply it themselves; for one row Ceres's block loss is the same thing), the
// feasibility as FeasibilityGuard, the poses constant.
Minimum SolveWithCeres(Scene& s, const std::shared_ptr<ceres::LossFunction>& loss) {
  s.Reset();
  const Eigen::VectorXd start = s.Stacked();
  std::vector<Factor> factors = MakeFactors(s, loss);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (Factor& f : factors) {
    ceres::CostFunction* cost = f.feasible ? new FeasibilityGuard(std::move(f.cost), f.feasible) : f.cost.release();
    problem.AddResidualBlock(cost, f.robust ? loss.get() : nullptr, f.blocks);
  }
  for (auto& pose : s.poses) problem.SetParameterBlockConstant(pose.data());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-14;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-12;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.BriefReport();
  return {start, s.Stacked(), summary.initial_cost, summary.final_cost};
}

// The dense solver stops where a step is below 1e-8 of |x| (its parameter tolerance; Ceres
// here only at 1e-12, or at a relative cost decrease of 1e-14), on a problem that converges at
// a fair rate, so both are within ~1e-7 of the minimum (|x| ≈ 8); measured: 4e-16 without a
// loss, 4e-8 with Huber's, 3e-8 with Cauchy's. 1e-6 leaves a margin and is far below the
// start's distance from the minimum (~5e-2) and the shift between the losses' minima (both
// checked). At a minimum the cost is flat to second order: ½ δᵀHδ with δ ≤ 1e-6 and H's
// entries ≤ ~1e3 here is ≤ ~1e-8 of a cost of ~100, so 1e-9 relative (measured 1e-14).
constexpr double kParameterTolerance = 1e-6, kCostTolerance = 1e-9;

void ExpectSameMinimum(const Minimum& dense, const Minimum& ceres, const std::string& what) {
  // The same cost at the same start: the dense solver counts ½ Σ ρ(r²) as Ceres does.
  EXPECT_NEAR(dense.initial_cost, ceres.initial_cost, 1e-12 * ceres.initial_cost) << what;
  EXPECT_LT(ceres.final_cost, ceres.initial_cost) << what;
  // The start is far from the minimum, compared with the tolerance: a solver that stopped
  // early would not pass.
  EXPECT_GT((ceres.x - ceres.start).cwiseAbs().maxCoeff(), 1e3 * kParameterTolerance) << what;
  std::printf("%s: parameters differ by %.2g, final costs by %.2g relative\n", what.c_str(),
              (dense.x - ceres.x).cwiseAbs().maxCoeff(), std::abs(dense.final_cost - ceres.final_cost) / ceres.final_cost);
  EXPECT_LE((dense.x - ceres.x).cwiseAbs().maxCoeff(), kParameterTolerance) << what;
  EXPECT_NEAR(dense.final_cost, ceres.final_cost, kCostTolerance * ceres.final_cost) << what;
}

TEST(DenseLmSolver, ReachesCeresMinimumWithoutALoss) {
  Scene s = MakeScene();
  ExpectSameMinimum(SolveWithDense(s, nullptr), SolveWithCeres(s, nullptr), "no loss");
}

TEST(DenseLmSolver, ReachesCeresMinimumWithRobustLosses) {
  Scene s = MakeScene();
  const Minimum plain = SolveWithDense(s, nullptr);
  const std::shared_ptr<ceres::LossFunction> huber = std::make_shared<ceres::HuberLoss>(2.0);
  const std::shared_ptr<ceres::LossFunction> cauchy = std::make_shared<ceres::CauchyLoss>(2.0);
  const Minimum dense_huber = SolveWithDense(s, huber.get()), dense_cauchy = SolveWithDense(s, cauchy.get());
  ExpectSameMinimum(dense_huber, SolveWithCeres(s, huber), "huber");
  ExpectSameMinimum(dense_cauchy, SolveWithCeres(s, cauchy), "cauchy");
  // The losses matter here (the outliers move the minimum by far more than the tolerance), so
  // a solver that ignored them or weighted the rows wrongly would not pass the above.
  EXPECT_GT((dense_huber.x - plain.x).cwiseAbs().maxCoeff(), 1e3 * kParameterTolerance);
  EXPECT_GT((dense_cauchy.x - dense_huber.x).cwiseAbs().maxCoeff(), 1e3 * kParameterTolerance);
}

TEST(DenseLmSolver, InfeasibleStartFailsAndLeavesTheBlocks) {
  Scene s = MakeScene();
  std::vector<Factor> factors = MakeFactors(s, nullptr);
  factors.back().feasible = [](double const* const*) { return false; };
  const Eigen::VectorXd start = s.Stacked();
  const DenseSolveResult result = SolveDense(factors, s.Variables(), nullptr, 10, 1e-6);
  EXPECT_FALSE(result.usable);
  EXPECT_EQ(result.termination, "FAILURE");
  EXPECT_EQ(result.iterations, 0);
  EXPECT_TRUE(s.Stacked() == start);
}

}  // namespace
}  // namespace bbc::optimizer_internal
