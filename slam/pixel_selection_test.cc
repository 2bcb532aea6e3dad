// Gradient-based pixel selection (docs/design.md, "The SLAM maths", sample points of the relative factors): the
// count meets the target on texture, the pixels are unique, inside the border, on strong
// gradients and spread; flat regions get pixels only through the coarser levels and only if
// they have a gradient; confidence gates; the seed decides; bad input throws.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "common/check.h"
#include "slam/pixel_selection.h"

namespace bbc {
namespace {

constexpr int kWidth = 640, kHeight = 480;
constexpr double kPi = 3.14159265358979323846;

// Value noise: random values on a grid of `spacing` pixels, bilinearly interpolated.
std::vector<double> ValueNoise(int width, int height, int spacing, std::mt19937& rng) {
  const int gw = width / spacing + 2, gh = height / spacing + 2;
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<double> grid(static_cast<size_t>(gw) * gh);
  for (double& g : grid) g = uniform(rng);
  std::vector<double> out(static_cast<size_t>(width) * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double fx = static_cast<double>(x) / spacing, fy = static_cast<double>(y) / spacing;
      const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
      const double ax = fx - ix, ay = fy - iy;
      auto at = [&](int gx, int gy) { return grid[static_cast<size_t>(gy) * gw + gx]; };
      out[static_cast<size_t>(y) * width + x] = (1 - ay) * ((1 - ax) * at(ix, iy) + ax * at(ix + 1, iy)) +
                                                ay * ((1 - ax) * at(ix, iy + 1) + ax * at(ix + 1, iy + 1));
    }
  return out;
}

// Multi-frequency texture: value noise at 4, 8, 16 and 32 pixels plus slanted stripes.
cv::Mat TexturedImage(int width = kWidth, int height = kHeight, unsigned seed = 3) {
  std::mt19937 rng(seed);
  std::vector<double> sum(static_cast<size_t>(width) * height, 0.0);
  const std::pair<int, double> octaves[] = {{4, 20.0}, {8, 30.0}, {16, 35.0}, {32, 30.0}};
  for (const auto& [spacing, amplitude] : octaves) {
    const std::vector<double> noise = ValueNoise(width, height, spacing, rng);
    for (size_t i = 0; i < sum.size(); ++i) sum[i] += amplitude * noise[i];
  }
  cv::Mat image(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double stripes = 15.0 * std::sin(0.21 * x + 0.13 * y);
      const double v = 128.0 + sum[static_cast<size_t>(y) * width + x] + stripes;
      image.at<uint8_t>(y, x) = static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  return image;
}

// Central-difference gradient magnitude, 0 on the image edge.
double GradientMagnitude(const cv::Mat& gray, int x, int y) {
  if (x < 1 || y < 1 || x + 1 >= gray.cols || y + 1 >= gray.rows) return 0;
  const double gx = 0.5 * (gray.at<uint8_t>(y, x + 1) - gray.at<uint8_t>(y, x - 1));
  const double gy = 0.5 * (gray.at<uint8_t>(y + 1, x) - gray.at<uint8_t>(y - 1, x));
  return std::hypot(gx, gy);
}

PixelSelectionOptions Options(int target) {
  PixelSelectionOptions options;
  options.target_count = target;
  return options;
}

void ExpectUniqueInside(const std::vector<Eigen::Vector2i>& pixels, int width, int height, int border) {
  std::set<std::pair<int, int>> seen;
  for (const Eigen::Vector2i& p : pixels) {
    EXPECT_GE(p.x(), border);
    EXPECT_GE(p.y(), border);
    EXPECT_LT(p.x(), width - border);
    EXPECT_LT(p.y(), height - border);
    EXPECT_TRUE(seen.insert({p.x(), p.y()}).second) << "duplicate " << p.transpose();
  }
}

TEST(PixelSelection, CountNearTargetOnTexture) {
  const cv::Mat image = TexturedImage();
  for (int target : {100, 500, 2000, 5000}) {
    const std::vector<Eigen::Vector2i> pixels = SelectPixels(image, Options(target));
    EXPECT_GE(static_cast<double>(pixels.size()), 0.8 * target) << "target " << target;
    EXPECT_LE(static_cast<double>(pixels.size()), 1.2 * target) << "target " << target;
    ExpectUniqueInside(pixels, kWidth, kHeight, 4);
  }
}

TEST(PixelSelection, UniqueInBoundsOutsideBorder) {
  const cv::Mat image = TexturedImage();
  for (int border : {0, 1, 9}) {
    PixelSelectionOptions options = Options(3000);
    options.border = border;
    const std::vector<Eigen::Vector2i> pixels = SelectPixels(image, options);
    ASSERT_FALSE(pixels.empty());
    ExpectUniqueInside(pixels, kWidth, kHeight, border);
  }
  // A border that leaves nothing, and an image too small for the border.
  PixelSelectionOptions options = Options(100);
  options.border = kHeight / 2;
  EXPECT_TRUE(SelectPixels(image, options).empty());
  EXPECT_TRUE(SelectPixels(TexturedImage(8, 8), Options(10)).empty());
  // A non-continuous view gives the same as its copy.
  const cv::Rect roi(10, 20, 300, 200);
  EXPECT_EQ(SelectPixels(image(roi), Options(400)), SelectPixels(image(roi).clone(), Options(400)));
}

TEST(PixelSelection, PixelsOnStrongGradients) {
  const cv::Mat image = TexturedImage();
  double image_mean = 0;
  int count = 0;
  for (int y = 4; y < kHeight - 4; ++y)
    for (int x = 4; x < kWidth - 4; ++x, ++count) image_mean += GradientMagnitude(image, x, y);
  image_mean /= count;
  for (int target : {500, 2000}) {
    const std::vector<Eigen::Vector2i> pixels = SelectPixels(image, Options(target));
    ASSERT_FALSE(pixels.empty());
    double selected_mean = 0;
    for (const Eigen::Vector2i& p : pixels) selected_mean += GradientMagnitude(image, p.x(), p.y());
    selected_mean /= pixels.size();
    EXPECT_GT(selected_mean, 1.75 * image_mean) << "target " << target << ", image mean " << image_mean;
  }
}

TEST(PixelSelection, SpreadOverTheImage) {
  const cv::Mat image = TexturedImage();
  constexpr int kGrid = 4;
  for (int target : {500, 2000}) {
    const std::vector<Eigen::Vector2i> pixels = SelectPixels(image, Options(target));
    std::vector<int> share(kGrid * kGrid, 0);
    for (const Eigen::Vector2i& p : pixels) ++share[(p.y() * kGrid / kHeight) * kGrid + p.x() * kGrid / kWidth];
    const double fair = static_cast<double>(pixels.size()) / (kGrid * kGrid);
    for (int i = 0; i < kGrid * kGrid; ++i) {
      EXPECT_GT(share[i], 0.5 * fair) << "grid cell " << i << ", target " << target;
      EXPECT_LT(share[i], 1.5 * fair) << "grid cell " << i << ", target " << target;
    }
  }
}

// Left half textured, right half `right(x, y)`.
cv::Mat HalfImage(const std::function<uint8_t(int, int)>& right) {
  cv::Mat image = TexturedImage();
  for (int y = 0; y < kHeight; ++y)
    for (int x = kWidth / 2; x < kWidth; ++x) image.at<uint8_t>(y, x) = right(x, y);
  return image;
}

int CountRightOf(const std::vector<Eigen::Vector2i>& pixels, int x_min) {
  int n = 0;
  for (const Eigen::Vector2i& p : pixels) n += p.x() >= x_min;
  return n;
}

TEST(PixelSelection, PerfectlyFlatHalfGetsNone) {
  const cv::Mat image = HalfImage([](int, int) { return uint8_t{128}; });
  for (int target : {500, 2000}) {
    const std::vector<Eigen::Vector2i> pixels = SelectPixels(image, Options(target));
    // Central differences reach one pixel into the flat half.
    EXPECT_EQ(CountRightOf(pixels, kWidth / 2 + 1), 0) << "target " << target;
    EXPECT_GE(static_cast<double>(pixels.size()), 0.8 * target) << "target " << target;
  }
  const cv::Mat flat(kHeight, kWidth, CV_8UC1, cv::Scalar(77));
  EXPECT_TRUE(SelectPixels(flat, Options(1000)).empty());
}

TEST(PixelSelection, WeakGradientHalfGetsPixelsFromCoarserLevels) {
  // Stripes of period 32 and amplitude 60: peak gradient 60 · 2π / 32 ≈ 11.8 grey levels,
  // median ≈ 8.3, so the level-0 threshold (≈ 15.3) is out of reach; level 2's (≈ 8.6) is not.
  const cv::Mat image = HalfImage([](int x, int y) {
    return static_cast<uint8_t>(std::lround(128.0 + 60.0 * std::sin(2 * kPi * (x + 0.5 * y) / 32.0)));
  });
  const int x_min = kWidth / 2 + 2 * 32;  // away from the blocks the texture's thresholds reach
  PixelSelectionOptions options = Options(1000);
  const std::vector<Eigen::Vector2i> pixels = SelectPixels(image, options);
  EXPECT_GT(CountRightOf(pixels, x_min), 50);
  for (const Eigen::Vector2i& p : pixels) {
    if (p.x() >= x_min) {
      EXPECT_GT(GradientMagnitude(image, p.x(), p.y()), 5.0) << p.transpose();
    }
  }
  options.pyramid_levels = 1;
  EXPECT_EQ(CountRightOf(SelectPixels(image, options), x_min), 0);
}

TEST(PixelSelection, ConfidenceGates) {
  const cv::Mat image = TexturedImage();
  // Checkerboard of 16-pixel squares, 0.2 and 0.9, and a NaN patch.
  cv::Mat confidence(kHeight, kWidth, CV_32FC1);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) confidence.at<float>(y, x) = ((x / 16 + y / 16) % 2) ? 0.2f : 0.9f;
  for (int y = 100; y < 164; ++y)
    for (int x = 200; x < 264; ++x) confidence.at<float>(y, x) = std::numeric_limits<float>::quiet_NaN();
  auto unconfident = [&](const Eigen::Vector2i& p) { return !(confidence.at<float>(p.y(), p.x()) >= 0.5f); };

  PixelSelectionOptions options = Options(1000);
  int ungated = 0;
  for (const Eigen::Vector2i& p : SelectPixels(image, options, confidence)) ungated += unconfident(p);
  EXPECT_GT(ungated, 200);  // min_confidence 0 gates nothing but NaN

  options.min_confidence = 0.5;
  const std::vector<Eigen::Vector2i> pixels = SelectPixels(image, options, confidence);
  EXPECT_GE(pixels.size(), 800u);
  for (const Eigen::Vector2i& p : pixels) EXPECT_FALSE(unconfident(p)) << p.transpose();
}

TEST(PixelSelection, DeterministicBySeed) {
  const cv::Mat image = TexturedImage();
  PixelSelectionOptions options = Options(1000);
  options.seed = 1;
  const std::vector<Eigen::Vector2i> a = SelectPixels(image, options);
  EXPECT_EQ(a, SelectPixels(image, options));
  options.seed = 2;
  const std::vector<Eigen::Vector2i> b = SelectPixels(image, options);
  ASSERT_FALSE(a.empty());
  EXPECT_NE(a, b);
  std::set<std::pair<int, int>> in_a;
  for (const Eigen::Vector2i& p : a) in_a.insert({p.x(), p.y()});
  int shared = 0;
  for (const Eigen::Vector2i& p : b) shared += in_a.count({p.x(), p.y()});
  EXPECT_LT(shared, static_cast<int>(0.9 * b.size()));
}

void ExpectThrowNaming(const std::function<void()>& call, const std::string& name) {
  try {
    call();
    ADD_FAILURE() << "no throw, expected one naming " << name;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
}

TEST(PixelSelection, BadInputThrows) {
  const cv::Mat image = TexturedImage(64, 48);
  const PixelSelectionOptions ok = Options(50);
  ExpectThrowNaming([&] { SelectPixels(cv::Mat(), ok); }, "empty");
  ExpectThrowNaming([&] { SelectPixels(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(0)), ok); }, "CV_8UC1");
  ExpectThrowNaming([&] { SelectPixels(cv::Mat(48, 64, CV_32FC1, cv::Scalar(0)), ok); }, "CV_8UC1");
  ExpectThrowNaming([&] { SelectPixels(image, ok, cv::Mat(48, 64, CV_8UC1, cv::Scalar(1))); }, "confidence");
  ExpectThrowNaming([&] { SelectPixels(image, ok, cv::Mat(48, 63, CV_32FC1, cv::Scalar(1))); }, "confidence");

  const std::vector<std::pair<std::string, std::function<void(PixelSelectionOptions&)>>> bad = {
      {"target_count", [](PixelSelectionOptions& o) { o.target_count = 0; }},
      {"block_size", [](PixelSelectionOptions& o) { o.block_size = 0; }},
      {"threshold_offset", [](PixelSelectionOptions& o) { o.threshold_offset = -1; }},
      {"threshold_offset", [](PixelSelectionOptions& o) { o.threshold_offset = std::nan(""); }},
      {"pyramid_levels", [](PixelSelectionOptions& o) { o.pyramid_levels = 0; }},
      {"pyramid_levels", [](PixelSelectionOptions& o) { o.pyramid_levels = 20; }},
      {"level_threshold_factor", [](PixelSelectionOptions& o) { o.level_threshold_factor = 0; }},
      {"level_threshold_factor", [](PixelSelectionOptions& o) { o.level_threshold_factor = 1.5; }},
      {"border", [](PixelSelectionOptions& o) { o.border = -1; }},
      {"min_confidence", [](PixelSelectionOptions& o) { o.min_confidence = -0.1; }},
  };
  EXPECT_EQ(ok.Validate(), "");
  for (const auto& [name, spoil] : bad) {
    PixelSelectionOptions options = ok;
    spoil(options);
    EXPECT_NE(options.Validate().find(name), std::string::npos) << options.Validate();
    ExpectThrowNaming([&] { SelectPixels(image, options); }, name);
  }
}

}  // namespace
}  // namespace bbc
