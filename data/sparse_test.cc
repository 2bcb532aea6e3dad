#include "data/sparse.h"

#include <gtest/gtest.h>

#include <set>

#include "common/check.h"
#include "data/frame.h"
#include "data/synth_dataset.h"
#include "synth/render.h"
#include "synth/trajectory.h"

namespace bbc {
namespace {

struct TestFrame {
  cv::Mat gray, depth;
};

const TestFrame& Textured() {
  static const TestFrame frame = [] {
    synth::SynthOptions options;
    options.width = 304;
    options.height = 228;
    const synth::SynthSequence sequence(options, 0, 30.0);
    const synth::RenderedFrame r = sequence.Render(options.Camera(), 0.5, 0);
    return TestFrame{ToGray(r.bgr), r.depth};
  }();
  return frame;
}

std::set<std::pair<int, int>> Pixels(const SparsePoints& p) {
  std::set<std::pair<int, int>> s;
  for (const auto& px : p.pixel) s.insert({px.x(), px.y()});
  return s;
}

TEST(SparseSampler, FastPicksStrongSpreadCornersOnValidDepth) {
  const TestFrame& f = Textured();
  SparseOptions options;
  const SparseSample s = SampleSparse(f.gray, f.depth, options, 1);
  ASSERT_EQ(s.input.size(), 125u);
  EXPECT_EQ(Pixels(s.input).size(), 125u);
  double closest = 1e9;
  for (size_t i = 0; i < s.input.size(); ++i) {
    EXPECT_EQ(s.input.depth[i], f.depth.at<float>(s.input.pixel[i].y(), s.input.pixel[i].x()));
    EXPECT_GT(s.input.depth[i], 0.0f);
    for (size_t j = 0; j < i; ++j) closest = std::min(closest, (s.input.pixel[i] - s.input.pixel[j]).cast<double>().norm());
  }
  // The textured frame has plenty of corners: the 8 px spread holds throughout.
  EXPECT_GE(closest, options.min_distance);
  // The strongest corner is taken.
  const std::vector<Corner> corners = DetectFast(f.gray, options.fast_threshold, 1);
  ASSERT_EQ(corners.size(), 1u);
  EXPECT_TRUE(Pixels(s.input).count({std::lround(corners[0].u), std::lround(corners[0].v)}));
  EXPECT_EQ(s.fit.uv, s.input.uv) << "without split the fit uses the input points";
}

TEST(SparseSampler, RandomTakesExactlyKDistinctValidPixels) {
  const TestFrame& f = Textured();
  SparseOptions options;
  options.protocol = "random";
  const SparseSample s = SampleSparse(f.gray, f.depth, options, 3);
  ASSERT_EQ(s.input.size(), 500u);
  EXPECT_EQ(Pixels(s.input).size(), 500u);
  // Uniform: both image halves get about half of the points.
  int left = 0;
  for (const auto& p : s.input.pixel) left += p.x() < f.depth.cols / 2;
  EXPECT_NEAR(left, 250, 50);
  cv::Mat sparse_depth = f.depth.clone();
  sparse_depth.setTo(0);
  sparse_depth(cv::Rect(0, 0, 10, 10)).setTo(2.0f);  // 100 valid pixels
  try {
    SampleSparse(f.gray, sparse_depth, options, 3, nullptr, "nyu frame 7");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "nyu frame 7: only 100 valid depth pixels, protocol random needs 500");
  }
}

TEST(SparseSampler, FastOrRandomDrawsOneProtocolPerSample) {
  const TestFrame& f = Textured();
  SparseOptions options;
  options.protocol = "fast_or_random";
  SparseOptions fast = options, random = options;
  fast.protocol = "fast";
  random.protocol = "random";
  int randoms = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    const SparseSample s = SampleSparse(f.gray, f.depth, options, seed);
    // Exactly one of the two protocols, with that protocol's own points for this seed.
    const SparseOptions& same = s.input.size() == 500u ? random : fast;
    ASSERT_TRUE(s.input.size() == 500u || s.input.size() == 125u) << s.input.size();
    EXPECT_EQ(Pixels(s.input), Pixels(SampleSparse(f.gray, f.depth, same, seed).input)) << seed;
    randoms += s.input.size() == 500u;
  }
  EXPECT_GT(randoms, 8);
  EXPECT_LT(randoms, 32);
  options.random_share = 0.0;
  for (uint64_t seed = 0; seed < 10; ++seed) EXPECT_EQ(SampleSparse(f.gray, f.depth, options, seed).input.size(), 125u);
  options.random_share = 1.0;
  for (uint64_t seed = 0; seed < 10; ++seed) EXPECT_EQ(SampleSparse(f.gray, f.depth, options, seed).input.size(), 500u);
  options.random_share = 1.5;
  EXPECT_EQ(options.Validate(), "random_share = 1.5: must be in [0, 1]");
}

TEST(SparseSampler, MixedAndSplitAreDisjoint) {
  const TestFrame& f = Textured();
  SparseOptions options;
  options.protocol = "mixed";
  const SparseSample mixed = SampleSparse(f.gray, f.depth, options, 4);
  EXPECT_EQ(mixed.input.size(), 500u);
  EXPECT_EQ(Pixels(mixed.input).size(), 500u);
  options.protocol = "fast";
  options.split = true;
  const SparseSample split = SampleSparse(f.gray, f.depth, options, 5);
  EXPECT_EQ(split.input.size(), 125u);
  EXPECT_EQ(split.fit.size(), 125u);
  const auto a = Pixels(split.input), b = Pixels(split.fit);
  for (const auto& p : a) EXPECT_FALSE(b.count(p)) << "input and fit share a pixel";
  // Different seeds give different splits of the same corners.
  const SparseSample other = SampleSparse(f.gray, f.depth, options, 6);
  EXPECT_NE(Pixels(other.input), a);
  EXPECT_EQ(Pixels(SampleSparse(f.gray, f.depth, options, 5).input), a) << "deterministic";
}

TEST(SparseSampler, NoiseStatisticsMatchTheConfig) {
  const TestFrame& f = Textured();
  SparseOptions options;
  options.protocol = "random";
  options.noise = true;
  double sum = 0, sum2 = 0;
  int n = 0, perturbed = 0, total = 0;
  for (uint64_t seed = 0; seed < 60; ++seed) {
    const SparseSample s = SampleSparse(f.gray, f.depth, options, seed);
    int draw_perturbed = 0;
    for (size_t i = 0; i < s.input.size(); ++i) {
      const float truth = f.depth.at<float>(s.input.pixel[i].y(), s.input.pixel[i].x());
      if (s.input.perturbed[i]) {
        ++draw_perturbed;
        const double ratio = std::abs(s.input.depth[i] / truth - 1.0);
        EXPECT_GE(ratio, options.noise_depth_min - 1e-5);
        EXPECT_LE(ratio, options.noise_depth_max + 1e-5);
      } else {
        EXPECT_EQ(s.input.depth[i], truth) << "unperturbed points keep the true pixel's depth";
      }
      const Eigen::Vector2f offset = s.input.uv[i] - s.input.pixel[i].cast<float>();
      // Points clamped at the border are biased; skip them.
      if (s.input.pixel[i].x() > 10 && s.input.pixel[i].y() > 10 && s.input.pixel[i].x() < f.depth.cols - 10 &&
          s.input.pixel[i].y() < f.depth.rows - 10) {
        sum += offset.x() + offset.y();
        sum2 += offset.squaredNorm();
        n += 2;
      }
    }
    EXPECT_EQ(draw_perturbed, 25) << "5 % of 500";
    perturbed += draw_perturbed;
    total += static_cast<int>(s.input.size());
  }
  EXPECT_NEAR(static_cast<double>(perturbed) / total, 0.05, 1e-9);
  EXPECT_NEAR(sum / n, 0.0, 0.05);
  EXPECT_NEAR(std::sqrt(sum2 / n), options.noise_pixel_sigma, 0.05 * options.noise_pixel_sigma);
}

TEST(SparseSampler, BlankImageHasTooFewPoints) {
  const cv::Mat gray(120, 160, CV_8UC1, cv::Scalar(128));
  const cv::Mat depth(120, 160, CV_32F, cv::Scalar(2.0f));
  try {
    SampleSparse(gray, depth, SparseOptions(), 0, nullptr, "blank.png");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("blank.png: too few sparse points (0 usable"), std::string::npos) << e.what();
  }
}

TEST(SparseSampler, CachedCornersReplaceDetection) {
  const TestFrame& f = Textured();
  std::vector<Corner> corners;
  for (int k = 0; k < 40; ++k) corners.push_back({10.0f + 7 * k, 50.0f + 3 * k, 100.0f - k});
  SparseOptions options;
  options.fast_points = 30;
  options.min_points = 5;
  const SparseSample s = SampleSparse(f.gray, f.depth, options, 0, &corners);
  ASSERT_EQ(s.input.size(), 30u);
  EXPECT_EQ(s.input.pixel[0], Eigen::Vector2i(10, 50)) << "strongest cached corner first";
  const cv::Mat map = RasterizeSparse(s.input, f.depth.size());
  EXPECT_EQ(cv::countNonZero(map), 30);
  EXPECT_EQ(map.at<float>(50, 10), s.input.depth[0]);
}

TEST(SparseOptions, ValidationNamesTheKey) {
  SparseOptions options;
  EXPECT_EQ(options.Validate(), "");
  options.protocol = "lidar";
  EXPECT_EQ(options.Validate(), "protocol = 'lidar': must be one of fast, random, mixed, fast_or_random");
}

}  // namespace
}  // namespace bbc
