#include "synth/scene.h"

#include <gtest/gtest.h>

#include <opencv2/core/utility.hpp>
#include <set>

#include "synth/world.h"
#include "synth/render.h"
#include "synth/texture.h"
#include "synth/trajectory.h"

namespace bbc::synth {
namespace {

RenderedFrame FirstFrame(const Scene& scene) {
  TrajectoryOptions trajectory;
  trajectory.frames = 2;
  const auto poses = GenerateTrajectory(scene, trajectory, scene.seed);
  return Render(scene, PinholeCamera(100, 100, 63.5, 47.5, 128, 96), poses[1].T_cam_world);
}

TEST(SynthScene, SameSeedSameSceneDifferentSeedDifferentScene) {
  const Json a = SceneToJson(GenerateScene(42));
  EXPECT_EQ(a, SceneToJson(GenerateScene(42)));
  EXPECT_NE(a, SceneToJson(GenerateScene(43)));
  const RenderedFrame f1 = FirstFrame(GenerateScene(42));
  const RenderedFrame f2 = FirstFrame(GenerateScene(42));
  const RenderedFrame f3 = FirstFrame(GenerateScene(43));
  EXPECT_EQ(cv::norm(f1.bgr, f2.bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(f1.depth, f2.depth, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(f1.depth, f3.depth, cv::NORM_L1), 100.0);
}

TEST(SynthScene, RenderingDoesNotDependOnTheThreadCount) {
  const Scene scene = GenerateScene(7);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const RenderedFrame one = FirstFrame(scene);
  cv::setNumThreads(2);
  const RenderedFrame two = FirstFrame(scene);
  cv::setNumThreads(threads);
  EXPECT_EQ(cv::norm(one.bgr, two.bgr, cv::NORM_INF), 0.0);
}

TEST(SynthScene, ScenesCoverEveryPrimitiveAndTexture) {
  std::set<ShapeKind> shapes;
  std::set<TextureKind> textures;
  for (uint64_t seed = 0; seed < 12; ++seed) {
    const Scene scene = GenerateScene(seed);
    ASSERT_EQ(scene.shapes.at(0).kind, ShapeKind::kRoom);
    EXPECT_GE(scene.footprints.size(), 4u) << "seed " << seed;
    EXPECT_GE(scene.lights.size(), 2u);
    for (const Shape& s : scene.shapes) shapes.insert(s.kind);
    for (const Material& m : scene.materials) textures.insert(m.kind);
  }
  EXPECT_EQ(shapes.size(), 5u);
  EXPECT_EQ(textures.size(), 6u);
}

// Standard deviation of the albedo's green channel over a 2 m × 2 m patch.
double TextureSpread(const Material& m) {
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int i = 0; i < 80; ++i) {
    for (int j = 0; j < 80; ++j) {
      const double g = EvaluateTexture(m, i * 0.025, j * 0.025).y();
      sum += g;
      sum2 += g * g;
      ++n;
    }
  }
  return std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
}

TEST(SynthTexture, LowTextureIsFlatAndTheOthersAreNot) {
  Material m;
  m.color_a = {0.8f, 0.7f, 0.5f};
  m.color_b = {0.2f, 0.15f, 0.1f};
  m.scale = 0.2;
  m.seed = 5;
  m.kind = TextureKind::kLowTexture;
  EXPECT_LT(TextureSpread(m), 0.02);
  for (TextureKind kind : {TextureKind::kNoise, TextureKind::kWood, TextureKind::kTiles,
                           TextureKind::kPoster, TextureKind::kChecker}) {
    m.kind = kind;
    EXPECT_GT(TextureSpread(m), 0.05) << TextureKindName(kind);
  }
  // Posters have sharp edges: some neighbouring samples 1 mm apart differ strongly.
  m.kind = TextureKind::kPoster;
  double largest_step = 0;
  for (int i = 0; i < 2000; ++i) {
    const double s = i * 0.001;
    largest_step = std::max(largest_step, double((EvaluateTexture(m, s, 0.31) - EvaluateTexture(m, s + 0.001, 0.31)).norm()));
  }
  EXPECT_GT(largest_step, 0.3);
}

TEST(SynthTrajectory, StaysInFreeSpaceSeesEverythingAndHasFastBursts) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const Scene scene = GenerateScene(seed);
    TrajectoryOptions options;
    options.frames = 150;
    const std::vector<StampedPose> poses = GenerateTrajectory(scene, options, seed);
    ASSERT_EQ(poses.size(), 150u);
    std::vector<double> steps;
    double largest_turn = 0;
    for (size_t i = 0; i < poses.size(); ++i) {
      const Eigen::Vector3d centre = poses[i].T_cam_world.Inverse().translation();
      EXPECT_TRUE(scene.IsFree(centre, options.margin - 1e-6)) << "seed " << seed << " frame " << i;
      EXPECT_NEAR(poses[i].timestamp, i / options.fps, 1e-12);
      if (i > 0) {
        steps.push_back((centre - poses[i - 1].T_cam_world.Inverse().translation()).norm());
        largest_turn = std::max(largest_turn, poses[i].T_cam_world.rotation().angularDistance(
                                                  poses[i - 1].T_cam_world.rotation()));
      }
    }
    std::vector<double> sorted = steps;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    EXPECT_NEAR(median, options.speed / options.fps, 0.5 * options.speed / options.fps);
    EXPECT_GT(sorted.back(), 2.0 * median) << "no fast-motion burst";
    EXPECT_LT(largest_turn, 10.0 * M_PI / 180.0) << "not smooth";
    EXPECT_GT(largest_turn, 1e-4);
    // The room is closed: every pixel of every frame has depth.
    const RenderedFrame frame = Render(scene, PinholeCamera(52, 52, 31.5, 23.5, 64, 48), poses[75].T_cam_world);
    double min_depth, max_depth;
    cv::minMaxLoc(frame.depth, &min_depth, &max_depth);
    EXPECT_GT(min_depth, 0.1);
    EXPECT_LT(max_depth, scene.room_size.norm());
  }
}

TEST(Rng, DeterministicAndInRange) {
  Rng a(3), b(3), c(4);
  EXPECT_EQ(a.Next(), b.Next());
  EXPECT_NE(a.Next(), c.Next());
  double sum = 0, sum2 = 0;
  for (int i = 0; i < 20000; ++i) {
    const double u = a.Uniform(2.0, 3.0);
    ASSERT_TRUE(u >= 2.0 && u < 3.0);
    const int k = a.UniformInt(-2, 2);
    ASSERT_TRUE(k >= -2 && k <= 2);
    const double n = a.Normal();
    sum += n;
    sum2 += n * n;
  }
  EXPECT_NEAR(sum / 20000, 0.0, 0.03);
  EXPECT_NEAR(sum2 / 20000, 1.0, 0.05);
}

}  // namespace
}  // namespace bbc::synth
