// The sparse depth factors (slam/sparse_depth_factors.h; docs/design.md, "The SLAM maths"):
// SparseDepthWeightFactor's residual, its analytic Jacobians against central differences on the
// ambient parameters and in the pose manifold's tangent space (and Ceres's GradientChecker), its
// degenerate cases and contracts; FixedPointsDepthWeightFactor's rows against the sparse factor.

#include "slam/sparse_depth_factors.h"

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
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

// ---- SparseDepthWeightFactor ----

struct SparseScene {
  Blocks blocks;  // pose, point, weights
};

// A point seen at a random sub-pixel position away from the bilinear kinks.
SparseScene MakeSparseScene(std::mt19937_64& rng) {
  const PinholeCamera camera = MakeCamera();
  const Pose T_cam_world = RandomPose(rng, 0.5, 0.5);
  Eigen::Vector2d uv;
  do uv = Eigen::Vector2d(Uniform(rng, 2, kWidth - 3), Uniform(rng, 2, kHeight - 3));
  while (!AwayFromKinks(uv.x(), uv.y()));
  const Eigen::Vector3d point_in_cam = camera.Unproject(uv, Uniform(rng, 1.5, 4.0));
  return {{PoseBlock(T_cam_world), T_cam_world.Inverse() * point_in_cam, RandomWeights(rng)}};
}

TEST(SparseDepthWeightFactor, ResidualIsDepthMinusBasisDepth) {
  const BasisDepth bd = MakeBases();
  const PinholeCamera camera = MakeCamera();
  DepthFactorOptions options;
  options.sigma = 0.1;
  const SparseDepthWeightFactor factor(&bd, camera, options);
  EXPECT_EQ(factor.num_residuals(), 1);
  EXPECT_EQ(factor.parameter_block_sizes(), (std::vector<int32_t>{7, 3, 4}));
  std::mt19937_64 rng(4);
  const SparseScene scene = MakeSparseScene(rng);
  const Pose T = PoseFromBlock(scene.blocks[0].data());
  const Eigen::Vector3d point_in_cam = T * Eigen::Vector3d(scene.blocks[1]);
  const Eigen::Vector2d uv = camera.Project(point_in_cam);
  Eigen::Vector4d bases;
  ASSERT_TRUE(bd.Sample(uv.x(), uv.y(), bases.data()));
  EXPECT_NEAR(Evaluate(factor, scene.blocks)[0], (point_in_cam.z() - bases.dot(scene.blocks[2])) / 0.1, 1e-9);
  EXPECT_TRUE(factor.Valid(Pointers(scene.blocks).data()));
}

TEST(SparseDepthWeightFactor, JacobiansMatchNumeric) {
  const BasisDepth bd = MakeBases(0.3, 0.6);
  const SparseDepthWeightFactor factor(&bd, MakeCamera());
  const PoseManifold pose_manifold;
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 25; ++trial) {
    const SparseScene scene = MakeSparseScene(rng);
    ASSERT_TRUE(factor.Valid(Pointers(scene.blocks).data()));
    ExpectJacobiansMatchNumeric(factor, scene.blocks, {&pose_manifold, nullptr, nullptr},
                                     "sparse trial " + std::to_string(trial));
  }
}

TEST(SparseDepthWeightFactor, CeresGradientCheckerAgrees) {
  const BasisDepth bd = MakeBases(0.6, 0.4);
  const SparseDepthWeightFactor factor(&bd, MakeCamera());
  const PoseManifold pose_manifold;
  const std::vector<const ceres::Manifold*> manifolds = {&pose_manifold, nullptr, nullptr};
  const ceres::GradientChecker checker(&factor, &manifolds, RiddersWithinOnePixel());
  std::mt19937_64 rng(6);
  for (int trial = 0; trial < 10; ++trial) {
    const SparseScene scene = MakeSparseScene(rng);
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(Pointers(scene.blocks).data(), 1e-6, &results)) << results.error_log;
  }
}

TEST(SparseDepthWeightFactor, DegenerateCasesAreSwitchedOffAndFinite) {
  const BasisDepth bd = MakeBases(0.5, 0.5, /*confidence=*/true);
  const PinholeCamera camera = MakeCamera();
  DepthFactorOptions options;
  options.min_confidence = 0.5;
  const SparseDepthWeightFactor factor(&bd, camera, options);
  const Eigen::VectorXd identity = PoseBlock(Pose::Identity());
  const Eigen::Vector4d w(2.0, 0.1, 0.1, 0.1);
  const auto blocks = [&](const Eigen::Vector3d& p) { return Blocks{identity, p, w}; };
  struct Case {
    const char* name;
    Eigen::Vector3d point;
  };
  // Behind the camera although x/z, y/z fall inside the image; at z = 0; outside; unconfident.
  const Case cases[] = {{"behind", {0.1, 0.1, -2.0}},
                        {"at z = 0", {0.1, 0.1, 0.0}},
                        {"closer than min_depth", {0.0, 0.0, 1e-5}},
                        {"outside", {5.0, 0.0, 2.0}},
                        {"unconfident", camera.Unproject({3.3, 20.2}, 2.0)},
                        {"not finite", {std::nan(""), 0.0, 2.0}}};
  for (const Case& c : cases) {
    EXPECT_FALSE(factor.Valid(Pointers(blocks(c.point)).data())) << c.name;
    ExpectSwitchedOff(factor, blocks(c.point), c.name);
  }
  Blocks nan_weights = blocks(camera.Unproject({40.3, 20.2}, 2.0));
  EXPECT_TRUE(factor.Valid(Pointers(nan_weights).data()));
  nan_weights[2][1] = std::nan("");
  EXPECT_FALSE(factor.Valid(Pointers(nan_weights).data()));
  ExpectSwitchedOff(factor, nan_weights, "NaN weight");
  // Without the confidence gate the unconfident pixel counts.
  const SparseDepthWeightFactor ungated(&bd, camera);
  EXPECT_TRUE(ungated.Valid(Pointers(blocks(camera.Unproject({3.3, 20.2}, 2.0))).data()));
  // Evaluation without Jacobians and with some of them only.
  const Blocks b = blocks(camera.Unproject({40.3, 20.2}, 2.0));
  double r = -1, J_point[3] = {1, 1, 1};
  double* some[3] = {nullptr, J_point, nullptr};
  EXPECT_TRUE(ungated.Evaluate(Pointers(b).data(), &r, some));
  EXPECT_TRUE(std::isfinite(r) && std::isfinite(J_point[0]));
}

TEST(SparseDepthWeightFactor, ContractsThrow) {
  const BasisDepth bd = MakeBases();
  EXPECT_TRUE(ThrowsErrorWith([&] { SparseDepthWeightFactor(nullptr, MakeCamera()); },
                              "SparseDepthWeightFactor: no BasisDepth"));
  EXPECT_TRUE(ThrowsErrorWith([&] { SparseDepthWeightFactor(&bd, PinholeCamera(50, 50, 30, 20, kWidth + 1, kHeight)); },
                              "SparseDepthWeightFactor: camera 65×48 but bases 64×48"));
  DepthFactorOptions bad;
  bad.sigma = 0;
  EXPECT_NE(bad.Validate(), "");
  EXPECT_TRUE(ThrowsErrorWith([&] { SparseDepthWeightFactor(&bd, MakeCamera(), bad); },
                              "SparseDepthWeightFactor: sigma = 0: must be > 0"));
  EXPECT_EQ(DepthFactorOptions().Validate(), "");
}

// ---- FixedPointsDepthWeightFactor ----

TEST(FixedPointsDepthWeightFactor, RowsEqualTheSparseFactor) {
  const BasisDepth bd = MakeBases(0.4, 0.6);
  const PinholeCamera camera = MakeCamera();
  std::mt19937_64 rng(36);
  const Pose T = RandomPose(rng, 0.3, 0.3);
  const Eigen::VectorXd w = RandomWeights(rng);
  const SparseDepthWeightFactor sparse(&bd, camera);
  Eigen::VectorXd depths(10);
  RowMajorMatrix bases(10, 4);
  std::vector<Eigen::VectorXd> points;
  for (int k = 0; k < 10; ++k) {
    const Eigen::Vector2d p(Uniform(rng, 1, kWidth - 2), Uniform(rng, 1, kHeight - 2));
    const Eigen::Vector3d X_cam = camera.Unproject(p, Uniform(rng, 1.0, 3.0));
    points.push_back(T.Inverse() * X_cam);
    Eigen::Vector4d b;
    const Eigen::Vector2d uv = camera.Project(X_cam);
    ASSERT_TRUE(bd.Sample(uv.x(), uv.y(), b.data()));
    depths[k] = X_cam.z();
    bases.row(k) = b.transpose();
  }
  const FixedPointsDepthWeightFactor fixed(depths, bases, 0.05);
  std::vector<Eigen::MatrixXd> J_fixed;
  const Eigen::VectorXd r_fixed = Evaluate(fixed, {w}, &J_fixed);
  for (int k = 0; k < 10; ++k) {
    std::vector<Eigen::MatrixXd> J;
    const Eigen::VectorXd r = Evaluate(sparse, {PoseBlock(T), points[k], w}, &J);
    EXPECT_NEAR(r_fixed[k], r[0], 1e-9) << k;
    EXPECT_LE((J_fixed[0].row(k) - J[2]).cwiseAbs().maxCoeff(), 1e-12) << k;
  }
  EXPECT_TRUE(ThrowsErrorWith([&] { FixedPointsDepthWeightFactor(depths, bases, 0.0); },
                              "FixedPointsDepthWeightFactor: sigma = 0: must be > 0"));
  EXPECT_TRUE(ThrowsErrorWith([&] { FixedPointsDepthWeightFactor(Eigen::VectorXd(3), bases, 0.05); },
                              "FixedPointsDepthWeightFactor: one depth per row"));
}

}  // namespace
}  // namespace bbc
