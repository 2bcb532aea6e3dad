// Factors over a body pose (slam/body_pose.h): the camera block of a body block is
// (T_world_body · T_body_cam)⁻¹, and a factor wrapped by BodyPoseCost gives the inner
// factor's residual at that camera block with Jacobians that match numeric ones (ambient and
// on the pose manifold).

#include "slam/body_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "common/camera.h"
#include "slam/point_factors.h"
#include "tests/support/jacobians.h"

namespace bbc {
namespace {

Pose RandomPose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return Pose(Eigen::Quaterniond(Eigen::AngleAxisd(u(rng), Eigen::Vector3d(u(rng), u(rng), 1).normalized())),
              Eigen::Vector3d(u(rng), u(rng), u(rng)));
}

TEST(BodyPose, CameraBlockIsTheInverseOfBodyTimesExtrinsic) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    const Pose T_world_body = RandomPose(rng), T_body_cam = RandomPose(rng);
    double body[kPoseSize];
    PoseToBlock(T_world_body, body);
    const Pose expected = (T_world_body * T_body_cam).Inverse();
    const Pose camera = CameraPoseFromBodyBlock(body, T_body_cam);
    EXPECT_LT((camera.translation() - expected.translation()).norm(), 1e-12);
    EXPECT_LT(camera.rotation().angularDistance(expected.rotation()), 1e-12);
    // And back.
    double again[kPoseSize];
    BodyBlockFromCameraPose(camera, T_body_cam, again);
    for (int k = 0; k < kPoseSize; ++k) EXPECT_NEAR(std::abs(again[k]), std::abs(body[k]), 1e-12);
  }
}

TEST(BodyPose, WrappedFactorMatchesTheInnerOneAndNumericJacobians) {
  const PinholeCamera camera(62.0, 62.0, 39.5, 29.5, 80, 60);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const Pose T_world_body = RandomPose(rng);
    const Pose T_body_cam(Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * u(rng), Eigen::Vector3d::UnitX())),
                          Eigen::Vector3d(0.05, -0.02, 0.1 * u(rng)));
    const Pose T_cam_world = (T_world_body * T_body_cam).Inverse();
    Eigen::Matrix<double, kPoseSize, 1> body, cam;
    PoseToBlock(T_world_body, body.data());
    PoseToBlock(T_cam_world, cam.data());
    Eigen::Vector3d point = T_cam_world.Inverse() * Eigen::Vector3d(u(rng), u(rng), 2.0 + u(rng));
    const Eigen::Vector2d observed(40 + 5 * u(rng), 30 + 5 * u(rng));
    const ReprojectionFactor inner(camera, observed, 0.7);
    const BodyPoseCost wrapped(std::make_unique<ReprojectionFactor>(camera, observed, 0.7), {true, false}, T_body_cam);
    const Eigen::VectorXd r_inner = testing_support::Evaluate(inner, {cam, point});
    const Eigen::VectorXd r_wrapped = testing_support::Evaluate(wrapped, {body, point});
    EXPECT_LT((r_inner - r_wrapped).norm(), 1e-9);
    const PoseManifold manifold;
    testing_support::ExpectJacobiansMatchNumeric(wrapped, {body, point}, {&manifold, nullptr},
                                                 "body reprojection trial " + std::to_string(trial), 1e-5);
  }
}

}  // namespace
}  // namespace bbc
