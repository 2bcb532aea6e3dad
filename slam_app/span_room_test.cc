#include "slam_app/span_room.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/check.h"

namespace bbc {
namespace {

// A fronto-parallel wall 2 m in front of the first camera; the second is 0.1 m to its right.
constexpr double kWall = 2.0;
const PinholeCamera kCamera(60, 60, 40, 30, 80, 60);

cv::Mat WallDepth(const Pose& T_cam_world) {
  cv::Mat d(kCamera.height(), kCamera.width(), CV_32FC1, cv::Scalar(0));
  const Pose T_world_cam = T_cam_world.Inverse();
  for (int y = 0; y < d.rows; ++y) {
    for (int x = 0; x < d.cols; ++x) {
      // The ray's intersection with the world plane z = kWall.
      const Eigen::Vector3d o = T_world_cam.translation(), r = T_world_cam.R() * kCamera.Ray({x, y});
      d.at<float>(y, x) = static_cast<float>((kWall - o.z()) / r.z() * kCamera.Ray({x, y}).z());
    }
  }
  return d;
}

const Pose kFirst = Pose::Identity();
const Pose kSecond = Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.1, 0, 0));  // T_cam_world

TEST(SpanRoom, OppositeErrorsOfTwoViewsAreNotShared) {
  SpanRoom room(kCamera);
  const cv::Mat g1 = WallDepth(kFirst), g2 = WallDepth(kSecond);
  room.Add(g1 + 0.1, g1, g1, kFirst);
  room.Add(g2 - 0.1, g2, g2, kSecond);
  const SpanRoomSummary s = room.Summary();
  EXPECT_EQ(s.pairs, 1);
  EXPECT_GT(s.covisible_share, 0.8);  // 0.1 m sideways at 2 m: most of the wall is in both
  EXPECT_NEAR(s.shared_share, 0.0, 1e-6);
  EXPECT_NEAR(s.in_span_rms, 0.1, 1e-5);
  EXPECT_NEAR(s.out_of_span_rms, 0.0, 1e-6);
}

TEST(SpanRoom, ABiasBothViewsHaveIsShared) {
  SpanRoom room(kCamera);
  const cv::Mat g1 = WallDepth(kFirst), g2 = WallDepth(kSecond);
  room.Add(g1 + 0.1, g1, g1, kFirst);
  room.Add(g2 + 0.1, g2, g2, kSecond);
  EXPECT_NEAR(room.Summary().shared_share, 1.0, 1e-6);
}

TEST(SpanRoom, TheFitErrorSplitsIntoOrthogonalParts) {
  SpanRoom room(kCamera);
  const cv::Mat g = WallDepth(kFirst);
  // In span 0.03 m, out of span 0.04 m: the fit's error is 0.05 m.
  room.Add(g + 0.07, g + 0.04, g, std::nullopt);
  const SpanRoomSummary s = room.Summary();
  EXPECT_EQ(s.pairs, 0);
  EXPECT_NEAR(s.in_span_rms, 0.03, 1e-5);
  EXPECT_NEAR(s.out_of_span_rms, 0.04, 1e-5);
  EXPECT_NEAR(s.fit_rms, 0.07, 1e-5);  // same sign: the parts add (orthogonal only for a least-squares best fit)
  EXPECT_TRUE(std::isnan(s.shared_share));
}

TEST(SpanRoom, AnOccludedPointIsNotCompared) {
  SpanRoom room(kCamera);
  const cv::Mat g1 = WallDepth(kFirst);
  cv::Mat g2 = WallDepth(kSecond);
  g2.setTo(0.5);  // something right in front of the second camera hides the wall
  room.Add(g1 + 0.1, g1, g1, kFirst);
  room.Add(g2 - 0.1, g2, g2, kSecond);
  EXPECT_EQ(room.Summary().covisible_points, 0);
}

TEST(SpanRoom, RefusesADepthOfAnotherSize) {
  SpanRoom room(kCamera);
  const cv::Mat small(10, 10, CV_32FC1, cv::Scalar(1));
  EXPECT_THROW(room.Add(small, small, small, kFirst), Error);
}

}  // namespace
}  // namespace bbc
