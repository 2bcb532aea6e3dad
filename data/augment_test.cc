#include "data/augment.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "data/synth_dataset.h"

namespace bbc {
namespace {

Frame MakeFrame() {
  synth::SynthOptions options;
  options.width = 640;
  options.height = 480;
  options.image_noise = 0;
  const synth::SynthSequence sequence(options, 1, 30.0);
  const synth::RenderedFrame r = sequence.Render(options.Camera(), 0.3, 0);
  Frame frame;
  frame.image = r.bgr;
  frame.depth = r.depth;
  frame.camera = options.Camera();
  frame.id = "test";
  return frame;
}

AugmentOptions Geometric() {
  AugmentOptions o;
  o.brightness = o.contrast = o.saturation = 0.0;
  return o;
}

TEST(Augment, PointsMoveWithTheImage) {
  // A smooth pattern, so that sampling a wrong position shows: the augmented image at a
  // moved point equals the original at the point, 3 px off it does not.
  Frame original = MakeFrame();
  for (int y = 0; y < original.image.rows; ++y) {
    for (int x = 0; x < original.image.cols; ++x) {
      const double v = 128 + 60 * std::sin(x / 9.0) + 60 * std::cos(y / 7.0);
      original.image.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
    }
  }
  std::vector<Corner> points;
  for (int y = 20; y < original.image.rows - 20; y += 13) {
    for (int x = 20; x < original.image.cols - 20; x += 17) points.push_back({float(x), float(y), float(points.size())});
  }
  const auto at = [](const cv::Mat& g, double u, double v) {
    cv::Mat patch;
    cv::getRectSubPix(g, cv::Size(1, 1), cv::Point2f(u, v), patch, CV_32F);
    return patch.at<float>(0, 0);
  };
  const cv::Mat gray = ToGray(original.image);
  for (uint64_t seed = 0; seed < 6; ++seed) {
    Frame frame = original;
    std::vector<Corner> moved = points;
    Augment(Geometric(), seed, &frame, &moved);
    ASSERT_EQ(frame.image.size(), cv::Size(304, 228));
    ASSERT_EQ(frame.depth.size(), cv::Size(304, 228));
    EXPECT_EQ(frame.camera.width(), 304);
    ASSERT_GT(moved.size(), 100u);
    const cv::Mat warped = ToGray(frame.image);
    double right = 0, wrong = 0;
    for (const Corner& m : moved) {
      const Corner& p = points[static_cast<size_t>(m.score)];  // the score carries the index
      right += std::abs(at(warped, m.u, m.v) - at(gray, p.u, p.v));
      wrong += std::abs(at(warped, m.u + 3, m.v) - at(gray, p.u, p.v));
    }
    EXPECT_LT(right / moved.size(), 2.5) << "seed " << seed;
    EXPECT_GT(wrong / moved.size(), 8.0) << "seed " << seed;
  }
}

TEST(Augment, DepthIsDividedByTheScaleAndIntrinsicsFollow) {
  const Frame original = MakeFrame();
  AugmentOptions o = Geometric();
  o.rotation_deg = 0;
  o.flip = false;
  for (uint64_t seed = 0; seed < 4; ++seed) {
    Frame frame = original;
    Augment(o, seed, &frame, nullptr);
    // Back-project augmented pixels, scale by s, project with the original camera: the
    // original depth there times 1/s is the augmented depth. Check on the ratio, which
    // recovers the same s at every valid pixel.
    const double zoom = frame.camera.fx() / original.camera.fx();
    const double scale = zoom / (250.0 / 480.0);
    int agree = 0, total = 0;
    for (int v = 5; v < frame.depth.rows - 5; v += 7) {
      for (int u = 5; u < frame.depth.cols - 5; u += 7) {
        const float d = frame.depth.at<float>(v, u);
        const Eigen::Vector3d ray = frame.camera.Ray(Eigen::Vector2d(u, v));
        const Eigen::Vector2d uv = original.camera.Project(ray);
        const int x = static_cast<int>(std::lround(uv.x())), y = static_cast<int>(std::lround(uv.y()));
        if (d <= 0 || x < 0 || y < 0 || x >= original.depth.cols || y >= original.depth.rows) continue;
        ++total;
        agree += std::abs(original.depth.at<float>(y, x) / scale - d) < 0.02 * d;
      }
    }
    EXPECT_GT(total, 500);
    EXPECT_GT(agree, 0.9 * total) << "seed " << seed;
  }
}

TEST(Augment, FlipsAboutHalfTheTimeAndDisabledIsACentreCrop) {
  Frame original = MakeFrame();
  AugmentOptions o = Geometric();
  o.rotation_deg = 0;
  o.max_scale = 1.0;
  o.resize_height = 0;
  o.crop_width = 640;
  o.crop_height = 480;
  int flips = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    Frame frame = original;
    Augment(o, seed, &frame, nullptr);
    cv::Mat mirrored;
    cv::flip(original.image, mirrored, 1);
    if (cv::norm(frame.image, mirrored, cv::NORM_INF) == 0) {
      ++flips;
    } else {
      EXPECT_EQ(cv::norm(frame.image, original.image, cv::NORM_INF), 0) << seed;
    }
  }
  EXPECT_GT(flips, 3);
  EXPECT_LT(flips, 17);
  AugmentOptions off;
  off.enabled = false;
  Frame a = original, b = original;
  Augment(off, 1, &a, nullptr);
  Augment(off, 2, &b, nullptr);
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0) << "no randomness when disabled";
  EXPECT_EQ(a.image.size(), cv::Size(304, 228));
}

// The base resize's size is what Augment gives without a crop, with or without the random
// part (the size bbc slam feeds the network: the training scale).
TEST(Augment, BaseResizeSizeIsTheUncroppedOutput) {
  AugmentOptions o;
  o.resize_height = 120;
  EXPECT_EQ(BaseResizeSize(o, cv::Size(320, 240)), cv::Size(160, 120));
  o.resize_height = 250;
  EXPECT_EQ(BaseResizeSize(o, cv::Size(640, 480)), cv::Size(333, 250));
  o.resize_height = 0;
  EXPECT_EQ(BaseResizeSize(o, cv::Size(640, 480)), cv::Size(640, 480));
  o.resize_height = 250;
  o.crop_width = o.crop_height = 0;
  for (bool enabled : {false, true}) {
    o.enabled = enabled;
    o.max_scale = o.min_scale = 1.0;
    o.rotation_deg = 0;
    Frame frame = MakeFrame();
    Augment(o, 3, &frame, nullptr);
    EXPECT_EQ(frame.image.size(), BaseResizeSize(o, cv::Size(640, 480))) << enabled;
  }
}

TEST(Augment, ColourJitterChangesOnlyColour) {
  Frame a = MakeFrame(), b = MakeFrame();
  AugmentOptions jitter;
  AugmentOptions plain = Geometric();
  Augment(jitter, 9, &a, nullptr);
  Augment(plain, 9, &b, nullptr);
  EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a.image, b.image, cv::NORM_L1), 0);
}

}  // namespace
}  // namespace bbc
