#include "common/depth_fill.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/check.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

cv::Mat RandomPoints(cv::Size size, int count, uint32_t seed, double (*depth)(int, int)) {
  std::mt19937 rng(seed);
  cv::Mat sparse(size, CV_32F, cv::Scalar(0));
  for (int i = 0; i < count; ++i) {
    const int x = static_cast<int>(rng() % size.width), y = static_cast<int>(rng() % size.height);
    sparse.at<float>(y, x) = static_cast<float>(depth(x, y));
  }
  return sparse;
}

double Plane(int x, int y) { return 2.0 + 0.01 * x - 0.02 * y; }
double Bumpy(int x, int y) { return 1.0 + ((x * 7 + y * 13) % 17) * 0.1; }

TEST(DepthFill, NearestAndDistanceEqualBruteForce) {
  for (const auto& [size, count] : {std::pair{cv::Size(37, 23), 5}, std::pair{cv::Size(64, 48), 60},
                                    std::pair{cv::Size(50, 40), 1}}) {
    const cv::Mat sparse = RandomPoints(size, count, 7 + count, Bumpy);
    const cv::Mat nearest = FillSparseDepth(sparse, FillKind::kNearest);
    const cv::Mat distance = DistanceToPoints(sparse);
    std::vector<cv::Point> points;
    cv::findNonZero(sparse > 0, points);
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x) {
        double best = 1e18;
        for (const cv::Point& p : points) best = std::min(best, std::hypot(p.x - x, p.y - y));
        ASSERT_NEAR(distance.at<float>(y, x), best, 1e-4) << x << "," << y;
        // The fill takes the depth of one of the closest points (ties: any of them).
        bool matches = false;
        for (const cv::Point& p : points) {
          if (std::abs(std::hypot(p.x - x, p.y - y) - best) < 1e-9 && sparse.at<float>(p) == nearest.at<float>(y, x)) matches = true;
        }
        ASSERT_TRUE(matches) << "pixel " << x << "," << y << " got " << nearest.at<float>(y, x);
      }
    }
  }
}

TEST(DepthFill, LinearReproducesAPlaneInsideTheHullAndIsNearestOutside) {
  const cv::Size size(80, 60);
  cv::Mat sparse = RandomPoints(size, 40, 3, Plane);
  // Four corner points: the hull is the whole image.
  for (const cv::Point& c : {cv::Point(0, 0), cv::Point(79, 0), cv::Point(0, 59), cv::Point(79, 59)}) {
    sparse.at<float>(c) = static_cast<float>(Plane(c.x, c.y));
  }
  const cv::Mat linear = FillSparseDepth(sparse, FillKind::kLinear);
  double worst = 0;
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) worst = std::max(worst, std::abs(linear.at<float>(y, x) - Plane(x, y)));
  }
  EXPECT_LT(worst, 1e-4) << "linear interpolation of a plane is the plane";
  const cv::Mat nearest = FillSparseDepth(sparse, FillKind::kNearest);
  EXPECT_GT(cv::norm(nearest, linear, cv::NORM_INF), 0.05) << "the nearest fill is piecewise constant";

  // Three points: outside their triangle the linear fill is the nearest fill.
  cv::Mat three(size, CV_32F, cv::Scalar(0));
  three.at<float>(10, 10) = 1.0f;
  three.at<float>(10, 50) = 2.0f;
  three.at<float>(40, 30) = 3.0f;
  const cv::Mat lin3 = FillSparseDepth(three, FillKind::kLinear);
  const cv::Mat near3 = FillSparseDepth(three, FillKind::kNearest);
  EXPECT_FLOAT_EQ(lin3.at<float>(59, 0), near3.at<float>(59, 0));
  EXPECT_FLOAT_EQ(lin3.at<float>(0, 79), 2.0f);
  EXPECT_NEAR(lin3.at<float>(10, 30), 1.5f, 1e-5) << "half-way along the top edge";
  EXPECT_NEAR(lin3.at<float>(20, 30), (1.0f + 2.0f + 3.0f) / 3, 1e-5) << "the centroid";
}

TEST(DepthFill, RefusesAnEmptyMapAndWrongTypes) {
  EXPECT_TRUE(ThrowsErrorWith([&] { FillSparseDepth(cv::Mat(10, 10, CV_32F, cv::Scalar(0)), FillKind::kLinear); },
                              "sparse depth fill: the 10×10 map has no point"));
  EXPECT_TRUE(ThrowsErrorWith([&] { FillSparseDepth(cv::Mat(10, 10, CV_8U, cv::Scalar(1)), FillKind::kNearest); },
                              "sparse depth fill: expected a CV_32FC1 map"));
  EXPECT_TRUE(ThrowsErrorWith([&] { ParseFillKind("cubic", "eval.baselines"); },
                              "eval.baselines = 'cubic': must be nearest or linear"));
  EXPECT_EQ(ParseFillKind("linear"), FillKind::kLinear);
}

}  // namespace
}  // namespace bbc
