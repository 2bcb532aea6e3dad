#include "data/synth_dataset.h"

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

#include <filesystem>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/check.h"
#include "common/file_util.h"
#include "common/pose.h"
#include "imageio/image_io.h"
#include "synth/render.h"
#include "synth/trajectory.h"

namespace fs = std::filesystem;

namespace bbc::synth {
namespace {

using testing_support::ThrowsErrorWith;

SynthOptions Small() {
  SynthOptions o;
  o.scenes = 2;
  o.frames = 4;
  o.width = 64;
  o.height = 48;
  o.preview_frames = 2;
  return o;
}

std::string Fresh(const std::string& name) { return testing_support::FreshDir("synth_dataset_" + name, false); }

TEST(SynthDataset, WritesTheDocumentedLayout) {
  const std::string out = Fresh("layout");
  const SynthOptions options = Small();
  const SynthSummary summary = WriteSynthDataset(options, out, false);
  EXPECT_EQ(summary.frames, 8);
  const Json meta = ReadJsonFile(out + "/dataset.json");
  EXPECT_EQ(meta["format"], "bbc-synth-native");
  EXPECT_EQ(meta["scenes"].size(), 2u);
  EXPECT_EQ(meta["synth"]["width"], 64);
  const std::string scene_dir = out + "/scene_0001";
  for (const char* file : {"intrinsics.txt", "poses.txt", "scene.json", "mesh.ply", "preview.png",
                           "overview.png", "trajectory.png", "rgb/000003.png", "depth/000003.png"}) {
    EXPECT_TRUE(fs::exists(scene_dir + "/" + file)) << file;
  }
  EXPECT_FALSE(fs::exists(scene_dir + "/rgb/000004.png"));

  // The files hold what the renderer produced for the recorded pose.
  const PinholeCamera camera = PinholeCamera::FromString(ReadFile(scene_dir + "/intrinsics.txt"), "intrinsics");
  EXPECT_EQ(camera, options.Camera());
  const std::vector<StampedPose> poses = ReadTumTrajectory(scene_dir + "/poses.txt");
  ASSERT_EQ(poses.size(), 4u);
  const Scene scene = MakeScene(options, 1);
  TrajectoryOptions trajectory;
  trajectory.frames = options.frames;
  const auto expected_poses = GenerateTrajectory(scene, trajectory, scene.seed);
  EXPECT_TRUE(poses[2].T_cam_world.IsApprox(expected_poses[2].T_cam_world, 1e-6));
  RenderOptions render;
  render.image_noise = options.image_noise;
  render.noise_seed = HashCombine(scene.seed, 2);
  const RenderedFrame frame = Render(scene, camera, expected_poses[2].T_cam_world, render);
  const cv::Mat depth = ReadDepthPng(scene_dir + "/depth/000002.png", options.depth_scale);
  EXPECT_LE(cv::norm(depth, frame.depth, cv::NORM_INF), 0.5 / options.depth_scale + 1e-6);
  const cv::Mat rgb = cv::imread(scene_dir + "/rgb/000002.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(rgb.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(rgb, frame.bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::imread(scene_dir + "/preview.png").cols, 2 * 64);
}

TEST(SynthDataset, OutputDoesNotDependOnThreads) {
  const std::string a = Fresh("threads1"), b = Fresh("threads2");
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  WriteSynthDataset(Small(), a, false);
  cv::setNumThreads(2);
  WriteSynthDataset(Small(), b, false);
  cv::setNumThreads(threads);
  for (const char* file : {"scene_0000/rgb/000001.png", "scene_0000/depth/000003.png",
                           "scene_0001/mesh.ply", "scene_0001/poses.txt"}) {
    EXPECT_EQ(ReadFile(a + "/" + file), ReadFile(b + "/" + file)) << file;
  }
  SynthOptions other = Small();
  other.seed = 2;
  const std::string c = Fresh("seed2");
  WriteSynthDataset(other, c, false);
  EXPECT_NE(ReadFile(a + "/scene_0000/depth/000001.png"), ReadFile(c + "/scene_0000/depth/000001.png"));
}

TEST(SynthDataset, FailureHalfWayLeavesNothingBehind) {
  const std::string parent = Fresh("failure");
  CreateDirectories(parent);
  SynthOptions options = Small();
  options.depth_scale = 60000;  // only 1.09 m fit in uint16: the first depth PNG fails
  try {
    WriteSynthDataset(options, parent + "/out", false);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be stored as uint16"), std::string::npos) << e.what();
  }
  EXPECT_EQ(testing_support::CountEntries(parent), 0u) << "no output and no partial folder";
}

TEST(SynthDataset, ExistingOutputIsKeptUnlessOverwriting) {
  const std::string out = Fresh("existing");
  CreateDirectories(out);
  WriteFileAtomic(out + "/keep.txt", "mine");
  EXPECT_TRUE(ThrowsErrorWith([&] { WriteSynthDataset(Small(), out, false); },
                              "synth_dataset_existing: output folder exists (use --overwrite to replace it)"));
  EXPECT_EQ(ReadFile(out + "/keep.txt"), "mine");
  SynthOptions bad = Small();
  bad.width = -3;
  try {
    WriteSynthDataset(bad, out, true);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "synth.width = -3: must be in [16, 8192]");
  }
  EXPECT_EQ(ReadFile(out + "/keep.txt"), "mine");
  // --overwrite replaces an output of ours only: the user's folder is refused and stays.
  EXPECT_TRUE(ThrowsErrorWith([&] { WriteSynthDataset(Small(), out, true); },
                              "synth_dataset_existing: --overwrite replaces only an output of bbc, and this folder holds "
                              "what bbc did not write ('keep.txt', no .bbc-output)"));
  EXPECT_EQ(ReadFile(out + "/keep.txt"), "mine");
  const std::string ours = Fresh("existing_ours");
  WriteSynthDataset(Small(), ours, false);
  WriteFileAtomic(ours + "/stale.txt", "from the first run");
  WriteSynthDataset(Small(), ours, true);
  EXPECT_FALSE(fs::exists(ours + "/stale.txt"));
  EXPECT_TRUE(fs::exists(ours + "/dataset.json"));
}

}  // namespace
}  // namespace bbc::synth
