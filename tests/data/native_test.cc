#include "data/native.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "common/check.h"
#include "common/file_util.h"
#include "data/synth_dataset.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

TEST(NativeDataset, ReadsWhatBbcSynthWrote) {
  const std::string out = testing::TempDir() + "/native_reader";
  fs::remove_all(out);
  synth::SynthOptions options;
  options.scenes = 2;
  options.frames = 5;
  options.width = 40;
  options.height = 30;
  synth::WriteSynthDataset(options, out, false);
  DatasetOptions d;
  d.kind = "native";
  d.path = out;
  const auto all = OpenDataset(d);
  ASSERT_EQ(all->size(), 10u);
  EXPECT_EQ(all->FrameId(7), "scene_0001/000002");
  const Frame frame = all->Get(7);
  EXPECT_EQ(frame.image.size(), cv::Size(40, 30));
  EXPECT_EQ(frame.camera, options.Camera());
  ASSERT_TRUE(frame.T_cam_world.has_value());
  EXPECT_NEAR(frame.timestamp, 2 / 30.0, 1e-6);
  d.split = "test";
  d.test_every = 5;
  EXPECT_EQ(OpenDataset(d)->size(), 2u);
  d.split = "train";
  EXPECT_EQ(OpenDataset(d)->size(), 8u);
  d.split = "all";
  d.path = out + "/scene_0000";
  try {
    OpenDataset(d);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("dataset.json"), std::string::npos);
  }
  d.kind = "kinect";
  EXPECT_THROW(OpenDataset(d), Error);

  // A poses.txt shorter than the images: an error naming it, not fewer frames.
  d.kind = "native";
  d.path = out;
  const std::string poses = out + "/scene_0001/poses.txt";
  std::string text = ReadFile(poses);
  text.erase(text.find_last_of('\n', text.size() - 2) + 1);  // the last line
  WriteFileAtomic(poses, text);
  try {
    OpenDataset(d);
    FAIL() << "no error for a short poses.txt";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene_0001/poses.txt: 4 poses for 5 images in rgb/"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace bbc
