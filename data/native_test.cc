#include "data/native.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "common/check.h"
#include "common/file_util.h"
#include "data/synth_dataset.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

// A fresh native dataset in `out`, written by the synthetic world.
synth::SynthOptions WriteNative(const std::string& out, int scenes, int frames, int width, int height) {
  fs::remove_all(out);
  synth::SynthOptions options;
  options.scenes = scenes;
  options.frames = frames;
  options.width = width;
  options.height = height;
  synth::WriteSynthDataset(options, out, false);
  return options;
}

DatasetOptions NativeAt(const std::string& path) {
  DatasetOptions d;
  d.kind = "native";
  d.path = path;
  return d;
}

TEST(NativeDataset, ReadsWhatBbcSynthWrote) {
  const std::string out = testing::TempDir() + "/native_reader";
  const synth::SynthOptions options = WriteNative(out, 2, 5, 40, 30);
  DatasetOptions d = NativeAt(out);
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
  EXPECT_TRUE(ThrowsErrorWith(
      [&] { OpenDataset(d); },
      "data.kind = 'kinect': must be one of native, nyu-mat, nyu-h5, scannet-sens, scannet-frames, tum, euroc"));

  // A poses.txt shorter than the images: an error naming it, not fewer frames.
  d.kind = "native";
  d.path = out;
  const std::string poses = out + "/scene_0001/poses.txt";
  const std::string original = ReadFile(poses);
  std::string text = original;
  text.erase(text.find_last_of('\n', text.size() - 2) + 1);  // the last line
  WriteFileAtomic(poses, text);
  try {
    OpenDataset(d);
    FAIL() << "no error for a short poses.txt";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene_0001/poses.txt: 4 poses for 5 images in rgb/"), std::string::npos)
        << e.what();
  }
  // A depth map missing: named itself, not blamed on poses.txt (restored first).
  WriteFileAtomic(poses, original);
  std::filesystem::remove(out + "/scene_0001/depth/000002.png");
  try {
    OpenDataset(d);
    FAIL() << "no error for a missing depth map";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene_0001/depth/000002.png: missing (poses.txt has 5 frames, so rgb/ and depth/ hold "
                                         "000000.png to 000004.png)"),
              std::string::npos)
        << e.what();
  }
}


// Found by fuzz_native (docs/reliability.md): a number too large for a double in dataset.json
// escaped as nlohmann's out_of_range, a non-string scene name as type_error.
TEST(NativeDataset, BadDatasetJsonIsOneErrorNamingIt) {
  const std::string out = testing::TempDir() + "/native_bad_json";
  WriteNative(out, 1, 2, 32, 24);
  const DatasetOptions d = NativeAt(out);
  const std::string json = ReadFile(out + "/dataset.json");
  const auto error_with = [&](const std::string& text) {
    WriteFileAtomic(out + "/dataset.json", text);
    try {
      OpenDataset(d);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_with("{\"format\": \"bbc-synth-native\", \"depth_scale\": 5996e869}").find("dataset.json: invalid JSON"),
            std::string::npos);
  EXPECT_NE(error_with("{\"format\": 7}").find("dataset.json: not a bbc-synth-native dataset"), std::string::npos);
  EXPECT_NE(error_with("[1, 2]").find("dataset.json: not a bbc-synth-native dataset"), std::string::npos);
  EXPECT_NE(error_with("{\"format\": \"bbc-synth-native\", \"depth_scale\": \"5000\", \"scenes\": []}")
                .find("dataset.json: missing or bad depth_scale"),
            std::string::npos);
  for (const char* scenes : {"[5]", "[\"../scene_0000\"]", "[\"\"]", "[\"..\"]"}) {
    const std::string message =
        error_with(std::string("{\"format\": \"bbc-synth-native\", \"depth_scale\": 5000, \"scenes\": ") + scenes + "}");
    EXPECT_NE(message.find("dataset.json: scene names must be folder names"), std::string::npos) << scenes << ": " << message;
  }
  WriteFileAtomic(out + "/dataset.json", json);
  EXPECT_EQ(OpenDataset(d)->size(), 2u);
}

}  // namespace
}  // namespace bbc
