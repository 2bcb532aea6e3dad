#include "common/depth_metrics.h"

#include <gtest/gtest.h>

namespace bbc {
namespace {

TEST(DepthMetrics, KnownValues) {
  // gt 2 m everywhere but one missing pixel; prediction 2.2 on half, exact on the other half.
  cv::Mat gt(2, 2, CV_32F, cv::Scalar(2.0f));
  gt.at<float>(1, 1) = 0.0f;
  cv::Mat pred(2, 2, CV_32F, cv::Scalar(2.0f));
  pred.at<float>(0, 0) = 2.2f;
  pred.at<float>(1, 1) = 100.0f;  // ignored: no ground truth
  const DepthMetrics m = ComputeDepthMetrics(pred, gt);
  EXPECT_EQ(m.pixels, 3);
  EXPECT_NEAR(m.rmse, std::sqrt(0.04 / 3), 1e-6);
  EXPECT_NEAR(m.mae, 0.2 / 3, 1e-6);
  EXPECT_NEAR(m.rel, 0.1 / 3, 1e-6);
  EXPECT_NEAR(m.irmse, 1e3 * std::sqrt(std::pow(1 / 2.2 - 0.5, 2) / 3), 1e-3);
  EXPECT_NEAR(m.delta1, 1.0, 1e-9);
  EXPECT_NEAR(m.within10, 2.0 / 3, 1e-9) << "|d|/gt = 10 % exactly is not within";
  const cv::Mat mask = (cv::Mat_<uint8_t>(2, 2) << 0, 1, 1, 1);
  EXPECT_NEAR(ComputeDepthMetrics(pred, gt, mask).rmse, 0.0, 1e-6);
  // Averages are per image.
  DepthMetrics a, b;
  a.rmse = 1, a.pixels = 10;
  b.rmse = 3, b.pixels = 1000;
  EXPECT_NEAR(AverageMetrics({a, b, DepthMetrics()}).rmse, 2.0, 1e-12);
  EXPECT_EQ(AverageMetrics({a, b, DepthMetrics()}).pixels, 2);
}

}  // namespace
}  // namespace bbc
