// The front end's feature tracker (frontend/feature_tracker.h) on synthetic textures shifted
// by known translations: tracks follow the shift to 0.1 px, new corners keep min_distance and
// the border, Detect tops up to max_features, ids stay unique and increasing, a blank image
// has no corners, a low-contrast one is found by the lowered threshold, and bad inputs throw.

#include "frontend/feature_tracker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <string>

#include "common/check.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

constexpr int kWidth = 160, kHeight = 120;

constexpr int kFine = 8;

// Random filled rectangles and discs of random grey levels between `low` and `high`, drawn
// at 8× the size with a slight blur: the continuous scene that Sample() images.
cv::Mat FineTexture(uint32_t seed, int low = 20, int high = 235) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> x(-10, kWidth + 10), y(-10, kHeight + 10), size(3, 16), grey(low, high);
  cv::Mat image(kHeight * kFine, kWidth * kFine, CV_8UC1, cv::Scalar((low + high) / 2));
  for (int i = 0; i < 260; ++i) {
    const cv::Point p(x(rng) * kFine, y(rng) * kFine);
    if (i % 2 == 0) {
      cv::rectangle(image, cv::Rect(p.x, p.y, size(rng) * kFine, size(rng) * kFine), cv::Scalar(grey(rng)), cv::FILLED);
    } else {
      cv::circle(image, p, size(rng) * kFine / 2, cv::Scalar(grey(rng)), cv::FILLED, cv::LINE_AA);
    }
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.6 * kFine);
  return image;
}

// The 160×120 image of `fine` moved by (dx, dy) pixels, multiples of 1/8: content at (u, v)
// appears at (u + dx, v + dy). Shifting the fine image by whole pixels and area-averaging
// makes the sub-pixel shift exact (no interpolation).
cv::Mat Sample(const cv::Mat& fine, double dx = 0.0, double dy = 0.0) {
  const cv::Mat A = (cv::Mat_<double>(2, 3) << 1, 0, std::round(dx * kFine), 0, 1, std::round(dy * kFine));
  cv::Mat moved, out;
  cv::warpAffine(fine, moved, A, fine.size(), cv::INTER_NEAREST, cv::BORDER_REFLECT_101);
  cv::resize(moved, out, cv::Size(kWidth, kHeight), 0, 0, cv::INTER_AREA);
  return out;
}

cv::Mat Texture(uint32_t seed, int low = 20, int high = 235) { return Sample(FineTexture(seed, low, high)); }

double MinPairDistance(const std::vector<Track>& tracks) {
  double best = 1e9;
  for (size_t i = 0; i < tracks.size(); ++i) {
    for (size_t j = i + 1; j < tracks.size(); ++j) best = std::min(best, (tracks[i].uv - tracks[j].uv).norm());
  }
  return best;
}

TEST(FeatureTrackerTest, TracksFollowAKnownShift) {
  const cv::Mat fine = FineTexture(1);
  const cv::Mat image = Sample(fine);
  for (const auto& [dx, dy] : {std::pair<double, double>(0.375, -0.25), {2.0, 1.0}, {-3.625, 2.5}}) {
    TrackerOptions options;
    options.max_features = 120;
    options.min_distance = 8;
    options.fast_threshold = 20;  // strong corners: the sub-pixel accuracy of KLT is under test
    FeatureTracker tracker(options);
    EXPECT_EQ(tracker.Track(image), 0);
    const int detected = tracker.Detect();
    ASSERT_GE(detected, 60);
    std::vector<Track> before = tracker.tracks();
    const int survived = tracker.Track(Sample(fine, dx, dy));
    EXPECT_EQ(survived, static_cast<int>(tracker.tracks().size()));
    EXPECT_GE(survived, 0.8 * detected) << dx << " " << dy;
    double worst = 0.0;
    for (const Track& t : tracker.tracks()) {
      const auto it = std::find_if(before.begin(), before.end(), [&t](const Track& b) { return b.id == t.id; });
      ASSERT_NE(it, before.end());
      worst = std::max(worst, (t.uv - it->uv - Eigen::Vector2d(dx, dy)).norm());
      EXPECT_EQ(t.age, 2);
    }
    std::printf("shift (%.3f, %.3f): %d of %d tracks kept, worst error %.3f px\n", dx, dy, survived, detected, worst);
    EXPECT_LT(worst, 0.1) << "shift " << dx << " " << dy;
  }
}

TEST(FeatureTrackerTest, CornersKeepMinDistanceAndBorder) {
  for (double min_distance : {6.0, 12.0, 20.0}) {
    TrackerOptions options;
    options.max_features = 1000;
    options.min_distance = min_distance;
    options.border = 10;
    FeatureTracker tracker(options);
    const cv::Mat fine = FineTexture(2);
    tracker.Track(Sample(fine));
    ASSERT_GT(tracker.Detect(), 5);
    EXPECT_GE(MinPairDistance(tracker.tracks()), min_distance);
    // The densest packing gives fewer than ~1.2 · area / d² points; more would mean the
    // spacing is not enforced.
    EXPECT_LT(tracker.tracks().size(), 1.2 * kWidth * kHeight / (min_distance * min_distance));
    // After a shift, new corners keep the distance from the moved tracks too.
    const std::vector<Track> old_tracks = tracker.tracks();
    tracker.Track(Sample(fine, 5.0, 3.0));
    std::set<int64_t> old_ids;
    for (const Track& t : old_tracks) old_ids.insert(t.id);
    tracker.Detect();
    for (const Track& a : tracker.tracks()) {
      EXPECT_GE(a.uv.x(), 10.0);
      EXPECT_LE(a.uv.x(), kWidth - 1 - 10.0);
      EXPECT_GE(a.uv.y(), 10.0);
      EXPECT_LE(a.uv.y(), kHeight - 1 - 10.0);
      if (old_ids.count(a.id)) continue;
      for (const Track& b : tracker.tracks()) {
        if (b.id == a.id) continue;
        EXPECT_GE((a.uv - b.uv).norm(), min_distance) << a.id << " " << b.id;
      }
    }
  }
}

TEST(FeatureTrackerTest, DetectTopsUpToMaxFeaturesWithFreshIds) {
  TrackerOptions options;
  options.max_features = 40;
  options.min_distance = 6;
  FeatureTracker tracker(options);
  tracker.Track(Texture(3));
  EXPECT_EQ(tracker.Detect(), 40);
  EXPECT_EQ(tracker.tracks().size(), 40u);
  EXPECT_EQ(tracker.Detect(), 0);
  int64_t max_id = -1;
  std::set<int64_t> ids;
  std::vector<int64_t> drop;
  for (const Track& t : tracker.tracks()) {
    EXPECT_GT(t.id, max_id);  // increasing with creation
    max_id = t.id;
    ids.insert(t.id);
    EXPECT_EQ(t.age, 1);
    if (drop.size() < 10) drop.push_back(t.id);
  }
  tracker.Remove(drop);
  EXPECT_EQ(tracker.tracks().size(), 30u);
  for (const Track& t : tracker.tracks()) EXPECT_EQ(std::count(drop.begin(), drop.end(), t.id), 0);
  EXPECT_EQ(tracker.Detect(), 10);
  EXPECT_EQ(tracker.tracks().size(), 40u);
  for (const Track& t : tracker.tracks()) {
    if (!ids.count(t.id)) {
      EXPECT_GT(t.id, max_id);
    }
  }
  tracker.Clear();
  EXPECT_TRUE(tracker.tracks().empty());
  EXPECT_EQ(tracker.Detect(), 40);
  for (const Track& t : tracker.tracks()) EXPECT_GT(t.id, max_id);
}

TEST(FeatureTrackerTest, BlankImageHasNoCornersAndLowContrastLowersTheThreshold) {
  TrackerOptions options;
  FeatureTracker blank(options);
  blank.Track(cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(128)));
  EXPECT_EQ(blank.Detect(), 0);
  EXPECT_TRUE(blank.tracks().empty());

  // Texture of 24 grey levels' contrast (less after the blur): no corner at threshold 20,
  // ~70 at 5 (26 of them spaced by min_distance inside the border).
  const cv::Mat faint = Texture(4, 116, 140);
  std::vector<cv::KeyPoint> at_20;
  cv::FAST(faint, at_20, 20, true);
  EXPECT_EQ(at_20.size(), 0u);
  FeatureTracker faint_tracker(options);
  faint_tracker.Track(faint);
  EXPECT_GE(faint_tracker.Detect(), 15);
  // Tracking into a blank image loses every track (KLT or the forward–backward check fails).
  EXPECT_EQ(faint_tracker.Track(cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(128))), 0);
}

TEST(FeatureTrackerTest, BadInputsThrow) {
  FeatureTracker tracker{TrackerOptions()};
  EXPECT_TRUE(ThrowsErrorWith([&] { tracker.Track(cv::Mat()); }, "feature tracker: empty image"));
  EXPECT_TRUE(ThrowsErrorWith([&] { tracker.Track(cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar(0, 0, 0))); },
                              "feature tracker: image type CV_8UC3, CV_8UC1 needed"));
  tracker.Track(Texture(5));
  tracker.Detect();
  try {
    tracker.Track(cv::Mat(kHeight / 2, kWidth / 2, CV_8UC1, cv::Scalar(0)));
    FAIL() << "size change accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("80x60"), std::string::npos) << e.what();
  }
  TrackerOptions bad;
  bad.klt_window = 20;
  try {
    FeatureTracker t(bad);
    FAIL() << "even window accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "TrackerOptions: klt_window = 20: must be odd and in [3, 101]");
  }
  bad = TrackerOptions();
  bad.max_features = 0;
  EXPECT_EQ(bad.Validate(), "max_features = 0: must be in [1, 100000]");
  EXPECT_EQ(TrackerOptions().Validate(), "");
}

}  // namespace
}  // namespace bbc

namespace bbc {
namespace {

// Realign: chaining KLT over many noisy frames drifts by a random walk; one step from the
// reference image goes back to the true shift (the front end's realign_px).
TEST(FeatureTrackerTest, RealignRemovesTheDriftOfChainedTracks) {
  const cv::Mat fine = FineTexture(5);
  TrackerOptions options;
  options.max_features = 80;
  options.fast_threshold = 20;
  FeatureTracker tracker(options);
  cv::RNG rng(3);
  const auto noisy = [&](double dx, double dy) {
    cv::Mat image = Sample(fine, dx, dy), noise(image.size(), CV_16S);
    rng.fill(noise, cv::RNG::NORMAL, 0, 20);
    image.convertTo(image, CV_16S);
    cv::Mat out;
    cv::Mat(image + noise).convertTo(out, CV_8U);
    return out;
  };
  tracker.Track(noisy(0, 0));
  ASSERT_GT(tracker.Detect(), 30);
  std::unordered_map<int64_t, Eigen::Vector2d> reference;
  for (const Track& t : tracker.tracks()) reference[t.id] = t.uv;
  const std::vector<cv::Mat> reference_pyramid = tracker.pyramid();
  double dx = 0, dy = 0;
  for (int frame = 1; frame <= 60; ++frame) {
    dx += 0.125 * (frame % 3);
    dy -= 0.125 * (frame % 2);
    tracker.Track(noisy(dx, dy));
  }
  const auto mean_error = [&] {
    double sum = 0;
    for (const Track& t : tracker.tracks()) sum += (t.uv - reference.at(t.id) - Eigen::Vector2d(dx, dy)).norm();
    return sum / tracker.tracks().size();
  };
  ASSERT_GT(tracker.tracks().size(), 20u);
  const double chained = mean_error();
  const int moved = tracker.Realign(reference_pyramid, reference, /*max_shift_px=*/3.0);
  const double realigned = mean_error();
  std::printf("after 60 noisy frames: chained tracks %.3f px off the true shift, realigned %.3f px (%d of %zu moved)\n",
              chained, realigned, moved, tracker.tracks().size());
  EXPECT_GT(moved, static_cast<int>(tracker.tracks().size()) / 2);
  EXPECT_LT(realigned, 0.6 * chained);
  EXPECT_LT(realigned, 0.25);
  // A track without a reference position, or a reference too far away, is left alone.
  std::unordered_map<int64_t, Eigen::Vector2d> far;
  for (const auto& [id, uv] : reference) far[id] = uv + Eigen::Vector2d(6, 0);
  const std::vector<Track> before = tracker.tracks();
  EXPECT_EQ(tracker.Realign(reference_pyramid, far, /*max_shift_px=*/3.0), 0);
  EXPECT_EQ(tracker.Realign(reference_pyramid, {}, 3.0), 0);
  for (size_t i = 0; i < before.size(); ++i) EXPECT_EQ(tracker.tracks()[i].uv, before[i].uv);
}

}  // namespace
}  // namespace bbc
