// The unseen world (unseen/unseen_world.h): its BVH agrees with a brute-force ray cast, its
// rooms are closed and its camera stays inside them, it is deterministic, and what it writes
// reads back through the TUM reader with poses, depth and the ground-truth mesh.

#include "unseen/unseen_world.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "common/check.h"
#include "data/dataset.h"
#include "tests/support/test_support.h"

namespace bbc::unseen {
namespace {

TEST(UnseenWorld, TheBvhFindsTheNearestTriangleAsABruteForceSearchDoes) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Triangle> triangles;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3f c(u(rng) * 3, u(rng) * 3, u(rng) * 3);
    triangles.push_back({c, c + 0.3f * Eigen::Vector3f(u(rng), u(rng), u(rng)), c + 0.3f * Eigen::Vector3f(u(rng), u(rng), u(rng)), k});
  }
  const TriangleScene scene(triangles);
  int hits = 0;
  for (int r = 0; r < 500; ++r) {
    // From anywhere towards a triangle's centre (those rays hit), one in five anywhere.
    const Eigen::Vector3f origin(u(rng) * 4, u(rng) * 4, u(rng) * 4);
    const Eigen::Vector3f direction = r % 5 == 0 ? Eigen::Vector3f(u(rng), u(rng), u(rng))
                                                 : Eigen::Vector3f((triangles[r % 300].a + triangles[r % 300].b +
                                                                    triangles[r % 300].c) / 3.0f - origin);
    float best = 1e30f;
    int best_material = -1;
    for (const Triangle& t : triangles) {
      // Brute force through a one-triangle scene each.
      RayHit h;
      if (TriangleScene({t}).Intersect(origin, direction, &h) && h.t < best) best = h.t, best_material = t.material;
    }
    RayHit hit;
    const bool found = scene.Intersect(origin, direction, &hit);
    ASSERT_EQ(found, best_material >= 0) << r;
    if (!found) continue;
    ++hits;
    EXPECT_FLOAT_EQ(hit.t, best);
    EXPECT_EQ(scene.triangles()[hit.triangle].material, best_material);
    EXPECT_LE(hit.normal.dot(direction), 0.0f);
    EXPECT_TRUE(scene.Occluded(origin, direction, 1e-4f, best * 1.001f));
    EXPECT_FALSE(scene.Occluded(origin, direction, 1e-4f, best * 0.999f));
  }
  EXPECT_GT(hits, 200);
}

TEST(UnseenWorld, RoomsAreClosedDeterministicAndTheCameraStaysInside) {
  const PinholeCamera camera = UnseenCamera(0.1);
  ASSERT_EQ(camera.width(), 64);
  for (uint64_t seed : {1u, 2u, 3u, 4u}) {
    const UnseenRoom room(seed);
    cv::Mat a, depth_a, b, depth_b;
    for (double t : {0.0, 1.0, 2.5}) {
      room.Render(camera, t, &a, &depth_a);
      // Closed: every ray hits a surface, none closer than 20 cm (the path keeps away from things).
      EXPECT_EQ(cv::countNonZero(depth_a > 0), 64 * 48) << "seed " << seed << " t " << t;
      double lo;
      cv::minMaxLoc(depth_a, &lo);
      EXPECT_GT(lo, 0.2) << "seed " << seed << " t " << t;
    }
    const UnseenRoom again(seed);
    again.Render(camera, 2.5, &b, &depth_b);
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(depth_a, depth_b, cv::NORM_INF), 0.0);
    // Smooth: 1/30 s apart the camera moves less than 3 cm.
    const Eigen::Vector3d p0 = room.PoseAt(1.0).Inverse().translation(), p1 = room.PoseAt(1.0 + 1 / 30.0).Inverse().translation();
    EXPECT_LT((p1 - p0).norm(), 0.03);
  }
}

TEST(UnseenWorld, SequencesReadBackThroughTheTumReader) {
  const std::string out = testing_support::FreshDir("unseen_write", false);
  UnseenOptions o;
  o.sequences = 1;
  o.frames = 4;
  o.scale = 0.1;
  const std::string first = WriteUnseenDataset(o, out, false);
  EXPECT_EQ(first, out + "/rgbd_dataset_freiburg3_unseen_0000");
  for (const char* file : {"rgb.txt", "depth.txt", "groundtruth.txt", "mesh.ply", "preview.png"}) {
    EXPECT_TRUE(std::filesystem::exists(first + "/" + file)) << file;
  }
  DatasetOptions d;
  d.kind = "tum";
  d.path = first;
  const auto dataset = OpenDataset(d);
  ASSERT_EQ(dataset->size(), 4u);
  const Frame frame = dataset->Get(2);
  EXPECT_EQ(frame.image.size(), cv::Size(64, 48));
  EXPECT_NEAR(frame.camera.fx(), 535.4 * 0.1, 1e-6);
  ASSERT_TRUE(frame.T_cam_world.has_value());
  const UnseenRoom room((static_cast<uint64_t>(o.seed) << 20) ^ 0x5eed0000ull);
  EXPECT_LT((frame.T_cam_world->translation() - room.PoseAt(2 / 30.0).translation()).norm(), 1e-5);
  EXPECT_EQ(cv::countNonZero(frame.depth > 0), 64 * 48);
  // Written again without --overwrite: refused, and the folder is untouched.
  EXPECT_TRUE(testing_support::ThrowsErrorWith([&] { WriteUnseenDataset(o, out, false); }, out));
  EXPECT_TRUE(std::filesystem::exists(first + "/rgb.txt"));
  UnseenOptions bad = o;
  bad.frames = 1;
  EXPECT_TRUE(testing_support::ThrowsErrorWith([&] { WriteUnseenDataset(bad, out + "_bad", false); },
                                               "unseen.frames = 1: must be in [2, 100000]"));
  EXPECT_FALSE(std::filesystem::exists(out + "_bad"));
}

}  // namespace
}  // namespace bbc::unseen
