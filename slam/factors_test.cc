// The SLAM factors (docs/design.md, "The SLAM maths"): every analytic Jacobian against central differences on the
// ambient parameters and in the manifold's tangent space, the basis gradient sampling, the
// pose manifold's transforms and Minus, the degenerate cases, and the marginalization (the
// Schur complement's factorization, and a linear problem whose reduced solve equals the
// joint one).

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/check.h"
#include "common/pose.h"
#include "runtime/basis_depth.h"
#include "slam/factors.h"
#include "slam/pose_manifold.h"
#include "tests/support/bases.h"
#include "tests/support/jacobians.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

using testing_support::Blocks;
using testing_support::Evaluate;
using testing_support::ExpectJacobiansMatchNumeric;
using testing_support::ExpectJacobiansNear;
using testing_support::NumericJacobians;
using testing_support::RowMajorMatrix;
using testing_support::TangentJacobians;

constexpr int kWidth = 64, kHeight = 48;

// Bases 1, x/W, y/H and a smooth bump centred at (cx, cy); the left quarter is unconfident.
BasisDepth MakeBases(double bump_x = 0.5, double bump_y = 0.5, bool confidence = false) {
  return testing_support::BumpBases(kWidth, kHeight, bump_x, bump_y, confidence ? 0.25 : 0.0);
}

PinholeCamera MakeCamera() { return PinholeCamera(50.0, 52.0, 31.7, 23.4, kWidth, kHeight); }

double Uniform(std::mt19937_64& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

Eigen::VectorXd RandomVector(std::mt19937_64& rng, int n, double scale) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = Uniform(rng, -scale, scale);
  return v;
}

Pose RandomPose(std::mt19937_64& rng, double angle, double translation) {
  const Eigen::Vector3d axis = RandomVector(rng, 3, 1.0).normalized();
  return Pose(Eigen::Quaterniond(Eigen::AngleAxisd(Uniform(rng, -angle, angle), axis)), RandomVector(rng, 3, translation));
}

Eigen::VectorXd PoseBlock(const Pose& T) {
  Eigen::VectorXd block(kPoseSize);
  PoseToBlock(T, block.data());
  return block;
}

// Weights whose depth is about 2 m over the image.
Eigen::VectorXd RandomWeights(std::mt19937_64& rng) {
  Eigen::VectorXd w(4);
  w << Uniform(rng, 1.8, 2.2), Uniform(rng, -0.5, 0.5), Uniform(rng, -0.5, 0.5), Uniform(rng, -0.4, 0.4);
  return w;
}

// Whether a pixel coordinate is away from the bilinear kinks (integers) and the border.
bool AwayFromKinks(double u, double v) {
  const double fu = u - std::floor(u), fv = v - std::floor(v);
  return u > 1 && v > 1 && u < kWidth - 2 && v < kHeight - 2 && fu > 0.05 && fu < 0.95 && fv > 0.05 && fv < 0.95;
}


// Residual 0, every Jacobian 0 and all finite.
void ExpectSwitchedOff(const ceres::CostFunction& f, const Blocks& blocks, const std::string& name) {
  std::vector<Eigen::MatrixXd> J;
  const Eigen::VectorXd r = Evaluate(f, blocks, &J);
  EXPECT_TRUE(r.allFinite()) << name;
  EXPECT_EQ(r.cwiseAbs().maxCoeff(), 0.0) << name;
  for (const Eigen::MatrixXd& m : J) {
    EXPECT_TRUE(m.allFinite()) << name;
    EXPECT_EQ(m.cwiseAbs().maxCoeff(), 0.0) << name;
  }
}

std::vector<const double*> Pointers(const Blocks& blocks) {
  std::vector<const double*> p;
  for (const Eigen::VectorXd& b : blocks) p.push_back(b.data());
  return p;
}

// Ceres's GradientChecker differentiates with Ridders' method, whose first step (1e-2 of
// the parameter by default) spans many pixels and so many bilinear kinks: start it small.
ceres::NumericDiffOptions RiddersWithinOnePixel() {
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-5;
  return options;
}

// ---- Pose manifold ----

TEST(PoseManifold, TransformsMatchPoseAndTheirJacobians) {
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const Pose T_cam_world = RandomPose(rng, 3.0, 1.0);
    Eigen::VectorXd block = PoseBlock(T_cam_world);
    const Eigen::Vector3d point = RandomVector(rng, 3, 2.0);
    EXPECT_TRUE(TransformToCamera(block.data(), point).isApprox(T_cam_world * point, 1e-12));
    EXPECT_TRUE(TransformToWorld(block.data(), point).isApprox(T_cam_world.Inverse() * point, 1e-12));
    // Jacobians w.r.t. all 7 ambient numbers, also off the unit sphere.
    if (trial % 2) block.tail<4>() *= 1.3;
    for (int inverse = 0; inverse < 2; ++inverse) {
      const auto f = [&](const Eigen::VectorXd& b, const Eigen::Vector3d& x) {
        return inverse ? TransformToWorld(b.data(), x) : TransformToCamera(b.data(), x);
      };
      Eigen::Matrix<double, 3, kPoseSize> d_pose;
      Eigen::Matrix3d d_point;
      if (inverse) TransformToWorld(block.data(), point, &d_pose, &d_point);
      else TransformToCamera(block.data(), point, &d_pose, &d_point);
      const double h = 1e-6;
      Eigen::Matrix<double, 3, kPoseSize> n_pose;
      Eigen::Matrix3d n_point;
      for (int i = 0; i < kPoseSize; ++i) {
        Eigen::VectorXd p = block, m = block;
        p[i] += h;
        m[i] -= h;
        n_pose.col(i) = (f(p, point) - f(m, point)) / (2 * h);
      }
      for (int i = 0; i < 3; ++i) {
        Eigen::Vector3d p = point, m = point;
        p[i] += h;
        m[i] -= h;
        n_point.col(i) = (f(block, p) - f(block, m)) / (2 * h);
      }
      EXPECT_LE((d_pose - n_pose).cwiseAbs().maxCoeff(), 1e-7) << "inverse " << inverse << "\n" << d_pose << "\n" << n_pose;
      EXPECT_LE((d_point - n_point).cwiseAbs().maxCoeff(), 1e-7) << "inverse " << inverse;
    }
  }
}

TEST(PoseManifold, MinusMatchesCeresAndItsJacobian) {
  const PoseManifold manifold = MakePoseManifold();
  EXPECT_EQ(manifold.AmbientSize(), kPoseSize);
  EXPECT_EQ(manifold.TangentSize(), kPoseTangentSize);
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::VectorXd x = PoseBlock(RandomPose(rng, 3.0, 1.0));
    // Steps from tiny (the series branch) to large (below π/2, where Ceres's Minus inverts Plus).
    const double scale = trial < 5 ? 1e-7 : (trial < 10 ? 1e-3 : 0.7);
    const Eigen::VectorXd delta = RandomVector(rng, kPoseTangentSize, scale);
    Eigen::VectorXd y(kPoseSize);
    ASSERT_TRUE(manifold.Plus(x.data(), delta.data(), y.data()));
    Eigen::Matrix<double, kPoseTangentSize, 1> ceres_minus;
    ASSERT_TRUE(manifold.Minus(y.data(), x.data(), ceres_minus.data()));
    EXPECT_LE((PoseMinus(y.data(), x.data()) - ceres_minus).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
    EXPECT_LE((PoseMinus(y.data(), x.data()) - delta).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
    // q and −q are one rotation.
    Eigen::VectorXd y_flipped = y;
    y_flipped.tail<4>() *= -1;
    EXPECT_LE((PoseMinus(y_flipped.data(), x.data()) - delta).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;

    // The Jacobian w.r.t. y's 7 numbers, also off the unit sphere.
    if (trial % 3 == 2) y.tail<4>() *= 0.8;
    Eigen::Matrix<double, kPoseTangentSize, kPoseSize> J, J_numeric;
    PoseMinus(y.data(), x.data(), &J);
    const double h = 1e-6;
    for (int i = 0; i < kPoseSize; ++i) {
      Eigen::VectorXd p = y, m = y;
      p[i] += h;
      m[i] -= h;
      J_numeric.col(i) = (PoseMinus(p.data(), x.data()) - PoseMinus(m.data(), x.data())) / (2 * h);
    }
    EXPECT_LE((J - J_numeric).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial << "\n" << J << "\n" << J_numeric;
  }
  // At y = x the Minus Jacobian times PlusJacobian is the identity (as for Ceres's MinusJacobian).
  const Eigen::VectorXd x = PoseBlock(RandomPose(rng, 2.0, 1.0));
  Eigen::Matrix<double, kPoseTangentSize, kPoseSize> J;
  EXPECT_LE(PoseMinus(x.data(), x.data(), &J).norm(), 1e-15);
  Eigen::Matrix<double, kPoseSize, kPoseTangentSize, Eigen::RowMajor> plus_jacobian;
  ASSERT_TRUE(manifold.PlusJacobian(x.data(), plus_jacobian.data()));
  EXPECT_TRUE((J * plus_jacobian).isApprox(Eigen::Matrix<double, 6, 6>::Identity(), 1e-12));
}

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
// RelativeDepthPairFactor, FixedPointsDepthWeightFactor ----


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

// ---- PriorWeightFactor ----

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

// ---- Marginalization ----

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
