#include "common/pose.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/check.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

Pose RandomPose(int k) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3 + k, Eigen::Vector3d(1, k, 2).normalized()));
  return Pose(q, Eigen::Vector3d(0.5 * k, -1.0 + k, 2.0 - 0.3 * k));
}

TEST(Pose, ComposeInverseAndPoints) {
  for (int k = 0; k < 5; ++k) {
    const Pose T_cam_world = RandomPose(k);
    EXPECT_TRUE((T_cam_world * T_cam_world.Inverse()).IsApprox(Pose::Identity(), 1e-12));
    EXPECT_TRUE((T_cam_world.Inverse() * T_cam_world).IsApprox(Pose::Identity(), 1e-12));
    const Eigen::Vector3d point_in_world(1.0, 2.0, 3.0);
    const Eigen::Vector3d point_in_cam = T_cam_world * point_in_world;
    EXPECT_LT((point_in_cam - (T_cam_world.R() * point_in_world + T_cam_world.translation())).norm(), 1e-12);
    EXPECT_LT((T_cam_world.Inverse() * point_in_cam - point_in_world).norm(), 1e-12);
    // Composition reads left to right: T_a_c = T_a_b * T_b_c.
    const Pose T_b_c = RandomPose(k + 7);
    EXPECT_LT(((T_cam_world * T_b_c) * point_in_world - T_cam_world * (T_b_c * point_in_world)).norm(), 1e-12);
  }
}

TEST(Pose, MatrixRoundTripAndValidation) {
  const Pose pose = RandomPose(3);
  EXPECT_TRUE(Pose::FromMatrix(pose.ToMatrix()).IsApprox(pose, 1e-12));
  Eigen::Matrix4d scaled = pose.ToMatrix();
  scaled.topLeftCorner<3, 3>() *= 1.1;
  EXPECT_TRUE(ThrowsErrorWith([&] { Pose::FromMatrix(scaled); }, "not a rigid transform"));
  Eigen::Matrix4d mirrored = Eigen::Matrix4d::Identity();
  mirrored(0, 0) = -1;
  EXPECT_TRUE(ThrowsErrorWith([&] { Pose::FromMatrix(mirrored); }, "not a rigid transform"));
  Eigen::Matrix4d infinite = Eigen::Matrix4d::Identity();
  infinite(0, 3) = -std::numeric_limits<double>::infinity();
  EXPECT_TRUE(ThrowsErrorWith([&] { Pose::FromMatrix(infinite); }, "not a rigid transform"));
}

TEST(Pose, TumLineHoldsCameraToWorld) {
  // A camera at (1, 2, 3) in the world, not rotated: TUM writes its position.
  const Pose T_world_cam(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 2, 3));
  const std::string line = ToTumLine({12.5, T_world_cam.Inverse()});
  EXPECT_EQ(line.rfind("12.500000 1.000000000 2.000000000 3.000000000 0.", 0), 0u) << line;
  const StampedPose back = FromTumLine(line, "test");
  EXPECT_DOUBLE_EQ(back.timestamp, 12.5);
  EXPECT_TRUE(back.T_cam_world.IsApprox(T_world_cam.Inverse(), 1e-9));
}

TEST(Pose, TumRoundTripOfRotatedPoses) {
  for (int k = 0; k < 5; ++k) {
    const StampedPose pose{1305031102.175304 + k, RandomPose(k)};
    const StampedPose back = FromTumLine(ToTumLine(pose), "test");
    EXPECT_NEAR(back.timestamp, pose.timestamp, 1e-6);
    EXPECT_TRUE(back.T_cam_world.IsApprox(pose.T_cam_world, 1e-8));
  }
}

TEST(Pose, TumFilesSkipCommentsAndNameBadLines) {
  const std::string path = testing::TempDir() + "/tum_test.txt";
  WriteTumTrajectory(path, {{0.0, RandomPose(1)}, {0.1, RandomPose(2)}}, "two poses");
  const std::vector<StampedPose> poses = ReadTumTrajectory(path);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_TRUE(poses[1].T_cam_world.IsApprox(RandomPose(2), 1e-8));
  {
    std::ofstream out(path, std::ios::app);
    out << "0.2 1 2 3 0 0 0\n";  // seven numbers
  }
  try {
    ReadTumTrajectory(path);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("tum_test.txt:5"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(ThrowsErrorWith([&] { FromTumLine("0 0 0 0 0 0 0 0", "zero quaternion"); },
                              "zero quaternion: quaternion norm 0 is not 1"));
  EXPECT_TRUE(ThrowsErrorWith([&] { ReadTumTrajectory(testing::TempDir() + "/missing.txt"); },
                              "missing.txt: cannot open trajectory file"));
}

TEST(Pose, InterpolationBetweenNeighboursOrNearestWithinTolerance) {
  const Pose a(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0));
  const Pose b(Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(1, 0, 0));
  const std::vector<TimedPose> samples = {{1.0, a}, {1.01, b}, {2.0, a}};
  const auto mid = InterpolatePose(samples, 1.0025, 0.02);
  ASSERT_TRUE(mid.has_value());
  EXPECT_NEAR(mid->translation().x(), 0.25, 1e-9);
  EXPECT_NEAR(mid->rotation().angularDistance(a.rotation()), 0.05, 1e-9);
  // 1.5 is 0.49 s from its neighbours: nothing within 0.02 s.
  EXPECT_FALSE(InterpolatePose(samples, 1.5, 0.02).has_value());
  // Only one neighbour within tolerance: that one.
  const auto near_end = InterpolatePose(samples, 2.01, 0.02);
  ASSERT_TRUE(near_end.has_value());
  EXPECT_TRUE(near_end->IsApprox(a));
  EXPECT_FALSE(InterpolatePose({}, 1.0, 0.02).has_value());
}

TEST(Pose, LookAtPutsTheTargetOnTheOpticalAxis) {
  const Eigen::Vector3d eye(1, 2, 1.5), target(3, -1, 0.5);
  const Pose T = Pose::LookAt(eye, target);
  EXPECT_LT((T * eye).norm(), 1e-12);  // the camera centre
  const Eigen::Vector3d t = T * target;
  EXPECT_NEAR(t.x(), 0, 1e-12);
  EXPECT_NEAR(t.y(), 0, 1e-12);
  EXPECT_NEAR(t.z(), (target - eye).norm(), 1e-12);
  EXPECT_GT((T * Eigen::Vector3d(3, -1, -5)).y(), 0);  // world down is image down
  const Pose down = Pose::LookAt(eye, eye - Eigen::Vector3d::UnitZ());  // degenerate "up"
  EXPECT_TRUE(down.ToMatrix().allFinite());
}

}  // namespace
}  // namespace bbc
