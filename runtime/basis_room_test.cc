#include "runtime/basis_room.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>

namespace bbc {
namespace {

constexpr int kW = 64, kH = 48;

cv::Mat Ramp(double a, double bx, double by) {
  cv::Mat m(kH, kW, CV_32FC1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) m.at<float>(y, x) = static_cast<float>(a + bx * x / kW + by * y / kH);
  return m;
}

TEST(BestFitWeights, RecoversATargetInTheSpanAndIgnoresMaskedPixels) {
  BasisDepth b;
  b.bases = {Ramp(1, 0, 0), Ramp(0, 1, 0), Ramp(0, 0, 1)};
  cv::Mat target = Ramp(2.0, 0.5, -0.25);
  const cv::Mat mask(kH, kW, CV_8UC1, cv::Scalar(255));
  target(cv::Rect(0, 0, 8, 8)).setTo(100.0f);  // outliers where the mask is off
  cv::Mat partial = mask.clone();
  partial(cv::Rect(0, 0, 8, 8)).setTo(0);
  const Eigen::VectorXd w = BestFitWeights(b, target, partial);
  EXPECT_NEAR(w[0], 2.0, 1e-5);
  EXPECT_NEAR(w[1], 0.5, 1e-5);
  EXPECT_NEAR(w[2], -0.25, 1e-5);
  EXPECT_GT(BestFitWeights(b, target, mask)[0], 2.1);  // the outliers count when not masked
  EXPECT_EQ(BestFitWeights(b, target, cv::Mat::zeros(kH, kW, CV_8UC1)).norm(), 0.0);
}

TEST(BasisLocality, SpikesAtThePointsAreLocalATextureIsNot) {
  // 12 input points, their 2-px discs the `near` mask.
  cv::Mat near = cv::Mat::zeros(kH, kW, CV_8UC1), spikes = cv::Mat::zeros(kH, kW, CV_32FC1);
  std::mt19937 rng(3);
  for (int k = 0; k < 12; ++k) {
    const cv::Point p(4 + static_cast<int>(rng() % (kW - 8)), 4 + static_cast<int>(rng() % (kH - 8)));
    cv::circle(near, p, 2, 255, -1);
    cv::circle(spikes, p, 1, 1.0, -1);
  }
  cv::Mat texture(kH, kW, CV_32FC1);
  cv::randu(texture, 0.0, 1.0);
  BasisDepth b;
  b.bases = {spikes, texture, Ramp(1, 0, 0)};
  const std::vector<double> l = BasisLocality(b, near);
  ASSERT_EQ(l.size(), 3u);
  EXPECT_GT(l[0], 4.0);
  EXPECT_NEAR(l[1], 1.0, 0.3);
  EXPECT_TRUE(std::isnan(l[2]));  // a constant has no high-frequency energy
}

}  // namespace
}  // namespace bbc
