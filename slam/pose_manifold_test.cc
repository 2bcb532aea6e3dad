// The pose manifold (slam/pose_manifold.h): TransformToCamera / TransformToWorld against Pose,
// their Jacobians and PoseMinus's against central differences on the 7 ambient numbers (also
// off the unit sphere), and PoseMinus against Ceres's Minus.

#include "slam/pose_manifold.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>

#include "common/pose.h"
#include "slam/factors_test_support.h"

namespace bbc {
namespace {

using namespace factors_test_support;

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

}  // namespace
}  // namespace bbc
