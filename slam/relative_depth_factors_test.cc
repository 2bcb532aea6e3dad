// The relative depth factors (slam/relative_depth_factors.h; docs/design.md, "The SLAM maths"):
// RelativeDepthWeightFactor's residual, its analytic Jacobians against central differences in
// the pose manifold's tangent space (and Ceres's GradientChecker), its weight Jacobian against
// the design formula (the basis gradient sampling), its degenerate cases and the depth-edge
// test; the optimizer's block factors (FixedPoseRelativeDepthFactor, RelativeDepthPairFactor on
// InterleavedBases): rows equal to the single factor's, Jacobians, infeasible rows, Select, and
// the robust loss applied per row.

#include "slam/relative_depth_factors.h"

#include <ceres/gradient_checker.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "runtime/basis_depth.h"
#include "slam/depth_factor_options.h"
#include "slam/factors_test_support.h"
#include "slam/pose_manifold.h"
#include "tests/support/jacobians.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using namespace factors_test_support;
using namespace testing_support;

// ---- RelativeDepthWeightFactor ----

struct RelativeScene {
  Eigen::Vector2d pixel_in_i;
  Blocks blocks;  // pose_i, pose_j, w_i, w_j
};

// Two views 0.1–0.3 m apart; pixel p of i lands in j away from the bilinear kinks.
RelativeScene MakeRelativeScene(std::mt19937_64& rng, const BasisDepth& bd_i) {
  const PinholeCamera camera = MakeCamera();
  for (;;) {
    const Pose T_i_world = RandomPose(rng, 0.5, 0.5);
    const Pose T_j_i = RandomPose(rng, 0.08, 0.2);
    const Eigen::Vector2d p(Uniform(rng, 0, kWidth - 1), Uniform(rng, 0, kHeight - 1));
    const Eigen::VectorXd w_i = RandomWeights(rng);
    Eigen::Vector4d b;
    bd_i.Sample(p.x(), p.y(), b.data());
    const Eigen::Vector3d point_in_j = T_j_i * camera.Unproject(p, b.dot(w_i));
    if (point_in_j.z() < 0.5) continue;
    const Eigen::Vector2d uv = camera.Project(point_in_j);
    if (!AwayFromKinks(uv.x(), uv.y())) continue;
    return {p, {PoseBlock(T_i_world), PoseBlock(T_j_i * T_i_world), w_i, RandomWeights(rng)}};
  }
}

TEST(RelativeDepthWeightFactor, ResidualFollowsTheDefinition) {
  const BasisDepth bd_i = MakeBases(0.3, 0.3), bd_j = MakeBases(0.7, 0.6);
  const PinholeCamera camera = MakeCamera();
  std::mt19937_64 rng(7);
  const RelativeScene scene = MakeRelativeScene(rng, bd_i);
  const RelativeDepthWeightFactor factor(&bd_i, &bd_j, camera, scene.pixel_in_i);
  EXPECT_EQ(factor.parameter_block_sizes(), (std::vector<int32_t>{7, 7, 4, 4}));
  Eigen::Vector4d b_i, b_j;
  ASSERT_TRUE(bd_i.Sample(scene.pixel_in_i.x(), scene.pixel_in_i.y(), b_i.data()));
  const Pose T_i = PoseFromBlock(scene.blocks[0].data()), T_j = PoseFromBlock(scene.blocks[1].data());
  const Eigen::Vector3d point_in_j = T_j * (T_i.Inverse() * camera.Unproject(scene.pixel_in_i, b_i.dot(scene.blocks[2])));
  const Eigen::Vector2d uv = camera.Project(point_in_j);
  ASSERT_TRUE(bd_j.Sample(uv.x(), uv.y(), b_j.data()));
  EXPECT_NEAR(Evaluate(factor, scene.blocks)[0], (point_in_j.z() - b_j.dot(scene.blocks[3])) / 0.05, 1e-8);
}

TEST(RelativeDepthWeightFactor, JacobiansMatchNumeric) {
  const BasisDepth bd_i = MakeBases(0.3, 0.3), bd_j = MakeBases(0.7, 0.6);
  const PoseManifold pose_manifold;
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 25; ++trial) {
    const RelativeScene scene = MakeRelativeScene(rng, bd_i);
    const RelativeDepthWeightFactor factor(&bd_i, &bd_j, MakeCamera(), scene.pixel_in_i);
    ASSERT_TRUE(factor.Valid(Pointers(scene.blocks).data()));
    ExpectJacobiansMatchNumeric(factor, scene.blocks, {&pose_manifold, &pose_manifold, nullptr, nullptr},
                                     "relative trial " + std::to_string(trial));
    const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, &pose_manifold, nullptr, nullptr};
    const ceres::GradientChecker checker(&factor, &manifolds, RiddersWithinOnePixel());
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(Pointers(scene.blocks).data(), 1e-6, &results)) << results.error_log;
  }
}

TEST(RelativeDepthWeightFactor, WeightJacobianIsTheDesignFormula) {
  // ∂r/∂w_i = (e₃ᵀ − ∇D_j(u) J_π(X_cj)) R_ji π⁻¹(p) B_i(p)ᵀ / sigma, ∂r/∂w_j = −B_j(u)ᵀ / sigma.
  const BasisDepth bd_i = MakeBases(0.3, 0.3), bd_j = MakeBases(0.7, 0.6);
  const PinholeCamera camera = MakeCamera();
  std::mt19937_64 rng(9);
  const RelativeScene scene = MakeRelativeScene(rng, bd_i);
  const RelativeDepthWeightFactor factor(&bd_i, &bd_j, camera, scene.pixel_in_i);
  std::vector<Eigen::MatrixXd> J;
  Evaluate(factor, scene.blocks, &J);
  const Pose T_i = PoseFromBlock(scene.blocks[0].data()), T_j = PoseFromBlock(scene.blocks[1].data());
  const Pose T_j_i = T_j * T_i.Inverse();
  Eigen::Vector4d b_i, b_j, du, dv;
  bd_i.Sample(scene.pixel_in_i.x(), scene.pixel_in_i.y(), b_i.data());
  const Eigen::Vector3d X = T_j_i * camera.Unproject(scene.pixel_in_i, b_i.dot(scene.blocks[2]));
  const Eigen::Vector2d uv = camera.Project(X);
  bd_j.SampleWithGradient(uv.x(), uv.y(), b_j.data(), du.data(), dv.data());
  const Eigen::RowVector2d grad_D(du.dot(scene.blocks[3]), dv.dot(scene.blocks[3]));
  Eigen::Matrix<double, 2, 3> J_pi;
  J_pi << camera.fx() / X.z(), 0, -camera.fx() * X.x() / (X.z() * X.z()), 0, camera.fy() / X.z(),
      -camera.fy() * X.y() / (X.z() * X.z());
  const Eigen::RowVector4d expected_i = (Eigen::RowVector3d(0, 0, 1) - grad_D * J_pi) * T_j_i.R() *
                                        camera.Ray(scene.pixel_in_i) * b_i.transpose() / 0.05;
  EXPECT_LE((J[2] - expected_i).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, expected_i.cwiseAbs().maxCoeff()));
  EXPECT_LE((J[3] + b_j.transpose() / 0.05).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(RelativeDepthWeightFactor, DegenerateCasesAreSwitchedOffAndFinite) {
  const BasisDepth bd_i = MakeBases(0.3, 0.3, /*confidence=*/true), bd_j = MakeBases(0.7, 0.6, /*confidence=*/true);
  const PinholeCamera camera = MakeCamera();
  const Eigen::VectorXd identity = PoseBlock(Pose::Identity());
  const Eigen::Vector4d w(2.0, 0.0, 0.0, 0.0);
  const Eigen::Vector2d centre(40.3, 24.6);
  DepthFactorOptions gated;
  gated.min_confidence = 0.5;
  {
    const RelativeDepthWeightFactor factor(&bd_i, &bd_j, camera, centre, gated);
    const Blocks ok = {identity, identity, w, w};
    EXPECT_TRUE(factor.Valid(Pointers(ok).data()));
    EXPECT_NEAR(Evaluate(factor, ok)[0], 0.0, 1e-9);  // same view, same depth
    // Negative back-projected depth.
    ExpectSwitchedOff(factor, {identity, identity, -w, w}, "negative depth in i");
    EXPECT_FALSE(factor.Valid(Pointers(Blocks{identity, identity, -w, w}).data()));
    // Frame j turned around: the point is behind it.
    const Eigen::VectorXd flipped = PoseBlock(Pose(Eigen::Quaterniond(Eigen::AngleAxisd(EIGEN_PI, Eigen::Vector3d::UnitY())),
                                                   Eigen::Vector3d::Zero()));
    ExpectSwitchedOff(factor, {identity, flipped, w, w}, "behind j");
    // Frame j shifted so that the point projects outside it.
    const Eigen::VectorXd shifted = PoseBlock(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-3.0, 0, 0)));
    ExpectSwitchedOff(factor, {identity, shifted, w, w}, "outside j");
    // Frame j shifted so that the point lands in j's unconfident left quarter.
    const Eigen::VectorXd to_left = PoseBlock(Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-1.15, 0, 0)));
    ExpectSwitchedOff(factor, {identity, to_left, w, w}, "unconfident in j");
    Blocks nan_pose = {identity, identity, w, w};
    nan_pose[1][6] = std::nan("");
    ExpectSwitchedOff(factor, nan_pose, "NaN pose");
  }
  const Blocks ok = {identity, identity, w, w};
  ExpectSwitchedOff(RelativeDepthWeightFactor(&bd_i, &bd_j, camera, {3.2, 20.5}, gated), ok, "unconfident in i");
  ExpectSwitchedOff(RelativeDepthWeightFactor(&bd_i, &bd_j, camera, {-0.5, 20.5}), ok, "pixel outside i");
  EXPECT_TRUE(RelativeDepthWeightFactor(&bd_i, &bd_j, camera, {3.2, 20.5}).Valid(Pointers(ok).data()));
}

// ---- The block factors of the optimizer: InterleavedBases, FixedPoseRelativeDepthFactor,
// RelativeDepthPairFactor ----

// Pixels of frame i (some on the unconfident quarter, some landing outside j) with the two
// poses and weights of one pair: the rows the block factors hold.
struct PairRows {
  std::vector<Eigen::Vector2d> pixels;
  RowMajorMatrix bases;
  Eigen::Matrix3Xd rays;
  Blocks blocks;  // pose_i, pose_j, w_i, w_j
};

// The two predictions of the block-factor tests, frame j's interleaved, and the camera.
struct PairSetup {
  explicit PairSetup(bool confidence = false)
      : bd_i(MakeBases(0.3, 0.3, confidence)), bd_j(MakeBases(0.7, 0.6, confidence)), interleaved_j(std::make_shared<const InterleavedBases>(bd_j)) {}
  BasisDepth bd_i, bd_j;
  std::shared_ptr<const InterleavedBases> interleaved_j;
  PinholeCamera camera = MakeCamera();
};

// T_j_i of the pose blocks [pose_i, pose_j, …].
Pose RelativePose(const Blocks& blocks) { return PoseFromBlock(blocks[1].data()) * PoseFromBlock(blocks[0].data()).Inverse(); }

PairRows MakePairRows(std::mt19937_64& rng, const BasisDepth& bd_i, int count) {
  const PinholeCamera camera = MakeCamera();
  PairRows rows;
  const Pose T_i_world = RandomPose(rng, 0.5, 0.5), T_j_i = RandomPose(rng, 0.08, 0.3);
  rows.blocks = {PoseBlock(T_i_world), PoseBlock(T_j_i * T_i_world), RandomWeights(rng), RandomWeights(rng)};
  rows.bases.resize(count, 4);
  rows.rays.resize(3, count);
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector2d p(Uniform(rng, 0, kWidth - 1), Uniform(rng, 0, kHeight - 1));
    rows.pixels.push_back(p);
    Eigen::Vector4d b;
    bd_i.Sample(p.x(), p.y(), b.data());
    rows.bases.row(k) = b.transpose();
    rows.rays.col(k) = camera.Ray(p);
  }
  return rows;
}

// Without and with the depth-edge test (a ratio of 1.01 catches the bases' own gradient in
// part of the cells, so both decisions are exercised).
class RelativeBlockFactorRows : public ::testing::TestWithParam<double> {};

TEST_P(RelativeBlockFactorRows, EqualTheSingleRelativeFactor) {
  const PairSetup setup(/*confidence=*/true);
  const auto& [bd_i, bd_j, interleaved_j, camera] = setup;
  DepthFactorOptions options;
  options.min_confidence = 0.5;
  options.max_cell_depth_ratio = GetParam();
  std::mt19937_64 rng(32);
  int valid = 0, off = 0;
  for (int trial = 0; trial < 5; ++trial) {
    const PairRows rows = MakePairRows(rng, bd_i, 60);
    const Pose T_j_i = RelativePose(rows.blocks);
    const RelativeDepthPairFactor pair(rows.bases, rows.rays, &bd_j, interleaved_j, camera, options);
    const FixedPoseRelativeDepthFactor fixed(rows.bases, rows.rays, T_j_i, &bd_j, interleaved_j, camera, options);
    EXPECT_EQ(pair.parameter_block_sizes(), (std::vector<int32_t>{7, 7, 4, 4}));
    EXPECT_EQ(fixed.parameter_block_sizes(), (std::vector<int32_t>{4, 4}));
    std::vector<Eigen::MatrixXd> J_pair, J_fixed;
    const Eigen::VectorXd r_pair = Evaluate(pair, rows.blocks, &J_pair);
    const Eigen::VectorXd r_fixed = Evaluate(fixed, {rows.blocks[2], rows.blocks[3]}, &J_fixed);
    for (int k = 0; k < static_cast<int>(rows.pixels.size()); ++k) {
      // Frame i's confidence gates the rows before they are built (the optimizer's cache).
      if (bd_i.SampleConfidence(rows.pixels[k].x(), rows.pixels[k].y()) < 0.5) continue;
      const RelativeDepthWeightFactor single(&bd_i, &bd_j, camera, rows.pixels[k], options);
      std::vector<Eigen::MatrixXd> J;
      const Eigen::VectorXd r = Evaluate(single, rows.blocks, &J);
      const std::string name = "trial " + std::to_string(trial) + " row " + std::to_string(k);
      if (!single.Valid(Pointers(rows.blocks).data())) {
        ++off;
        EXPECT_EQ(r_pair[k], 0.0) << name;
        EXPECT_EQ(r_fixed[k], 0.0) << name;
        for (int b = 0; b < 4; ++b) EXPECT_EQ(J_pair[b].row(k).cwiseAbs().maxCoeff(), 0.0) << name;
        continue;
      }
      ++valid;
      EXPECT_NEAR(r_pair[k], r[0], 1e-12 * std::max(1.0, std::abs(r[0]))) << name;
      EXPECT_NEAR(r_fixed[k], r[0], 1e-9 * std::max(1.0, std::abs(r[0]))) << name;
      for (int b = 0; b < 4; ++b) {
        EXPECT_LE((J_pair[b].row(k) - J[b]).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, J[b].cwiseAbs().maxCoeff())) << name;
      }
      for (int b = 0; b < 2; ++b) {
        EXPECT_LE((J_fixed[b].row(k) - J[b + 2]).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, J[b + 2].cwiseAbs().maxCoeff())) << name;
      }
    }
  }
  // Both kinds of row were seen.
  EXPECT_GT(valid, 50);
  EXPECT_GT(off, GetParam() > 0 ? 50 : 10);
}

INSTANTIATE_TEST_SUITE_P(DepthEdgeTest, RelativeBlockFactorRows, ::testing::Values(0.0, 1.01));

TEST(RelativeDepthWeightFactor, DepthEdgeInFrameJSwitchesTheRowOff) {
  // Frame j: a step from 2 m to 3 m at column 32; a point landing in the cell across it is off.
  BasisDepth bd_j;
  bd_j.bases.emplace_back(kHeight, kWidth, CV_32FC1, cv::Scalar(2.0f));
  bd_j.bases[0](cv::Rect(33, 0, kWidth - 33, kHeight)).setTo(3.0f);
  const BasisDepth bd_i = bd_j;
  DepthFactorOptions options;
  options.max_cell_depth_ratio = 1.05;
  const PinholeCamera camera = MakeCamera();
  const Eigen::VectorXd identity = PoseBlock(Pose::Identity()), w = Eigen::VectorXd::Ones(1);
  const Blocks blocks = {identity, identity, w, w};
  for (const auto& [u, off] : std::vector<std::pair<double, bool>>{{32.5, true}, {20.5, false}, {40.5, false}}) {
    const RelativeDepthWeightFactor factor(&bd_i, &bd_j, camera, Eigen::Vector2d(u, 20.5), options);
    EXPECT_EQ(factor.Valid(Pointers(blocks).data()), !off) << u;
    RowMajorMatrix bases(1, 1);
    bd_i.Sample(u, 20.5, bases.data());
    Eigen::Matrix3Xd rays(3, 1);
    rays.col(0) = camera.Ray(Eigen::Vector2d(u, 20.5));
    const FixedPoseRelativeDepthFactor fixed(bases, rays, Pose::Identity(), &bd_j, std::make_shared<const InterleavedBases>(bd_j), camera, options);
    double r = 0;
    EXPECT_EQ(fixed.EvaluateRow(0, w.data(), w.data(), &r, nullptr, nullptr) == FixedPoseRelativeDepthFactor::RowStatus::kOff, off) << u;
  }
  options.max_cell_depth_ratio = 0.5;
  EXPECT_NE(options.Validate(), "");
}

TEST(RelativeBlockFactors, JacobiansMatchNumeric) {
  const PairSetup setup;
  const auto& [bd_i, bd_j, interleaved_j, camera] = setup;
  const PoseManifold pose_manifold;
  std::mt19937_64 rng(33);
  for (int trial = 0; trial < 5; ++trial) {
    // Rows that land in j away from the bilinear kinks, so that central differences hold.
    const RelativeScene first = MakeRelativeScene(rng, bd_i);
    RowMajorMatrix bases(8, 4);
    Eigen::Matrix3Xd rays(3, 8);
    int n = 0;
    const Pose T_j_i = RelativePose(first.blocks);
    while (n < 8) {
      const Eigen::Vector2d p(Uniform(rng, 0, kWidth - 1), Uniform(rng, 0, kHeight - 1));
      Eigen::Vector4d b;
      bd_i.Sample(p.x(), p.y(), b.data());
      const Eigen::Vector3d X = T_j_i * camera.Unproject(p, b.dot(first.blocks[2]));
      if (X.z() < 0.5) continue;
      const Eigen::Vector2d uv = camera.Project(X);
      if (!AwayFromKinks(uv.x(), uv.y())) continue;
      bases.row(n) = b.transpose();
      rays.col(n) = camera.Ray(p);
      ++n;
    }
    const RelativeDepthPairFactor pair(bases, rays, &bd_j, interleaved_j, camera);
    ExpectJacobiansMatchNumeric(pair, first.blocks, {&pose_manifold, &pose_manifold, nullptr, nullptr},
                                     "pair trial " + std::to_string(trial));
    const FixedPoseRelativeDepthFactor fixed(bases, rays, T_j_i, &bd_j, interleaved_j, camera);
    ExpectJacobiansMatchNumeric(fixed, {first.blocks[2], first.blocks[3]}, {nullptr, nullptr},
                                     "fixed-pose trial " + std::to_string(trial));
  }
}

TEST(RelativeBlockFactors, InfeasibleRowsFailTheEvaluationAndSelectKeepsRows) {
  const PairSetup setup;
  const auto& [bd_i, bd_j, interleaved_j, camera] = setup;
  std::mt19937_64 rng(34);
  const PairRows rows = MakePairRows(rng, bd_i, 20);
  const Pose T_j_i = RelativePose(rows.blocks);
  const FixedPoseRelativeDepthFactor fixed(rows.bases, rows.rays, T_j_i, &bd_j, interleaved_j, camera);
  const RelativeDepthPairFactor pair(rows.bases, rows.rays, &bd_j, interleaved_j, camera);
  // Negative depths in i: every row is infeasible, and the evaluation fails.
  const Eigen::VectorXd w_negative = -rows.blocks[2];
  Eigen::VectorXd r(20);
  const double* fixed_params[2] = {w_negative.data(), rows.blocks[3].data()};
  EXPECT_FALSE(fixed.Evaluate(fixed_params, r.data(), nullptr));
  const double* pair_params[4] = {rows.blocks[0].data(), rows.blocks[1].data(), w_negative.data(), rows.blocks[3].data()};
  EXPECT_FALSE(pair.Evaluate(pair_params, r.data(), nullptr));
  double residual = 0;
  EXPECT_EQ(fixed.EvaluateRow(0, w_negative.data(), rows.blocks[3].data(), &residual, nullptr, nullptr),
            FixedPoseRelativeDepthFactor::RowStatus::kInfeasible);
  // Select: the chosen rows in order.
  const Eigen::VectorXd all = Evaluate(fixed, {rows.blocks[2], rows.blocks[3]});
  const std::unique_ptr<FixedPoseRelativeDepthFactor> some = fixed.Select({7, 2, 11});
  const Eigen::VectorXd picked = Evaluate(*some, {rows.blocks[2], rows.blocks[3]});
  ASSERT_EQ(picked.size(), 3);
  EXPECT_EQ(picked[0], all[7]);
  EXPECT_EQ(picked[1], all[2]);
  EXPECT_EQ(picked[2], all[11]);
  const std::unique_ptr<RelativeDepthPairFactor> some_pair = pair.Select({5});
  EXPECT_EQ(Evaluate(*some_pair, rows.blocks)[0], Evaluate(pair, rows.blocks)[5]);
  EXPECT_TRUE(ThrowsErrorWith([&] { fixed.Select({}); }, "FixedPoseRelativeDepthFactor::Select: no row"));
  EXPECT_TRUE(ThrowsErrorWith([&] { fixed.Select({20}); }, "FixedPoseRelativeDepthFactor::Select: no row 20"));
  EXPECT_TRUE(ThrowsErrorWith(
      [&] { FixedPoseRelativeDepthFactor(rows.bases, Eigen::Matrix3Xd(3, 3), T_j_i, &bd_j, interleaved_j, camera); },
      "FixedPoseRelativeDepthFactor: one ray per row"));
  // Interleaved bases of another prediction (3 bases, not 4).
  BasisDepth three = MakeBases();
  three.bases.pop_back();
  EXPECT_TRUE(ThrowsErrorWith(
      [&] {
        RelativeDepthPairFactor(rows.bases, rows.rays, &bd_j, std::make_shared<const InterleavedBases>(three), camera);
      },
      "RelativeDepthPairFactor: the interleaved bases of frame j do not match its BasisDepth"));
}

TEST(RelativeBlockFactors, LossPerRowGivesHalfTheSumOfRhoAndItsGradient) {
  const PairSetup setup;
  const auto& [bd_i, bd_j, interleaved_j, camera] = setup;
  std::mt19937_64 rng(35);
  const PairRows rows = MakePairRows(rng, bd_i, 30);
  const Pose T_j_i = RelativePose(rows.blocks);
  DepthFactorOptions options;
  options.sigma = 0.01;  // large whitened residuals: most rows beyond the Huber threshold
  const auto loss = std::make_shared<const ceres::HuberLoss>(1.0);
  const FixedPoseRelativeDepthFactor plain(rows.bases, rows.rays, T_j_i, &bd_j, interleaved_j, camera, options);
  const FixedPoseRelativeDepthFactor robust(rows.bases, rows.rays, T_j_i, &bd_j, interleaved_j, camera, options, loss);
  const Blocks weights = {rows.blocks[2], rows.blocks[3]};
  const Eigen::VectorXd r = Evaluate(plain, weights);
  std::vector<Eigen::MatrixXd> J_plain, J_robust;
  Evaluate(plain, weights, &J_plain);
  const Eigen::VectorXd r_robust = Evaluate(robust, weights, &J_robust);
  double half_rho = 0;
  int beyond = 0;
  for (int k = 0; k < r.size(); ++k) {
    double rho[3];
    loss->Evaluate(r[k] * r[k], rho);
    half_rho += 0.5 * rho[0];
    beyond += std::abs(r[k]) > 1.0;
  }
  EXPECT_GT(beyond, 5);
  EXPECT_NEAR(0.5 * r_robust.squaredNorm(), half_rho, 1e-9 * half_rho);
  // The gradient of ½ Σ r̃² is that of ½ Σ ρ(r²): J̃ᵀ r̃ = Σ ρ'(r²) r Jᵀ.
  for (int b = 0; b < 2; ++b) {
    Eigen::VectorXd expected = Eigen::VectorXd::Zero(4);
    for (int k = 0; k < r.size(); ++k) {
      double rho[3];
      loss->Evaluate(r[k] * r[k], rho);
      expected += rho[1] * r[k] * J_plain[b].row(k).transpose();
    }
    const Eigen::VectorXd got = J_robust[b].transpose() * r_robust;
    EXPECT_LE((got - expected).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, expected.cwiseAbs().maxCoeff())) << "block " << b;
  }
}

}  // namespace
}  // namespace bbc
