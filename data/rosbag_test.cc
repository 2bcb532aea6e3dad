#include "data/rosbag.h"

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <geometry_msgs/PoseStamped.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <thread>

#include "common/file_util.h"
#include "data/synth_dataset.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

std::string Fresh(const std::string& name) { return testing_support::FreshDir("rosbag_test_" + name, true); }

// A synthetic TUM sequence folder (64x48, 22 frames; one depth map missing, as in the writer).
std::string TumFolder() {
  static const std::string folder = [] {
    synth::SynthOptions options;
    options.scenes = 1;
    options.frames = 22;
    options.format_scale = 0.1;
    const std::string root = Fresh("folder") + "/tum";
    synth::WriteSynthFormat("tum", options, root, true);
    return root + "/rgbd_dataset_freiburg3_synth_0000";
  }();
  return folder;
}

std::unique_ptr<Dataset> Open(const std::string& kind, const std::string& path, const std::vector<double>& intrinsics = {},
                              const BagTopics& topics = {}) {
  DatasetOptions options;
  options.kind = kind;
  options.path = path;
  options.intrinsics = intrinsics;
  options.bag = topics;
  return OpenDataset(options);
}

void ExpectSameFrames(const Dataset& folder, const Dataset& bag) {
  ASSERT_EQ(folder.size(), bag.size());
  EXPECT_EQ(folder.skipped(), bag.skipped());
  for (size_t i = 0; i < folder.size(); ++i) {
    const Frame a = folder.Get(i), b = bag.Get(i);
    EXPECT_EQ(a.id, b.id) << i;
    EXPECT_EQ(folder.FrameId(i), bag.FrameId(i));
    EXPECT_EQ(a.timestamp, b.timestamp) << a.id;
    ASSERT_EQ(a.image.type(), b.image.type());
    ASSERT_EQ(a.image.size(), b.image.size());
    EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0) << a.id;
    ASSERT_EQ(a.depth.type(), b.depth.type());
    EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0) << a.id;
    EXPECT_EQ(a.camera.fx(), b.camera.fx());
    EXPECT_EQ(a.camera.fy(), b.camera.fy());
    EXPECT_EQ(a.camera.cx(), b.camera.cx());
    EXPECT_EQ(a.camera.cy(), b.camera.cy());
    ASSERT_EQ(a.T_cam_world.has_value(), b.T_cam_world.has_value()) << a.id;
    if (a.T_cam_world) {
      EXPECT_EQ(a.T_cam_world->translation(), b.T_cam_world->translation()) << a.id;
      EXPECT_EQ(a.T_cam_world->rotation().coeffs(), b.T_cam_world->rotation().coeffs()) << a.id;
    }
  }
}

TEST(Rosbag, ABagReadsFrameForFrameLikeItsFolderInEveryCompression) {
  ASSERT_TRUE(RosbagSupported());
  const auto folder = Open("tum", TumFolder());
  ASSERT_EQ(folder->size(), 21u);  // 22 images, one without depth
  EXPECT_EQ(folder->skipped(), 1u);
  for (const std::string compression : {"none", "bz2", "lz4"}) {
    SCOPED_TRACE(compression);
    const std::string bag = Fresh("compression_" + compression) + "/seq.bag";
    WriteTumBag(TumFolder(), bag, compression);
    const auto read = Open("rosbag", bag);
    EXPECT_EQ(read->kind(), "rosbag");
    ExpectSameFrames(*folder, *read);
  }
}

TEST(Rosbag, ADotBagGivenAsTumIsReadAsTumsBagAndSplitsLikeTheFolder) {
  const std::string bag = Fresh("as_tum") + "/rgbd_dataset_freiburg3_synth_0000.bag";
  WriteTumBag(TumFolder(), bag, "lz4");
  EXPECT_EQ(Open("tum", bag)->kind(), "rosbag");
  for (const std::string split : {"train", "test"}) {
    DatasetOptions a, b;
    a.kind = "tum";
    a.path = TumFolder();
    b.kind = "rosbag";
    b.path = bag;
    a.split = b.split = split;
    ExpectSameFrames(*OpenDataset(a), *OpenDataset(b));
  }
  // A depth scale is the TUM folder's (PNG units); a bag's depth carries its unit.
  DatasetOptions scaled;
  scaled.kind = "tum";
  scaled.path = bag;
  scaled.depth_scale = 1000;
  EXPECT_TRUE(testing_support::ThrowsErrorWith([&] { OpenDataset(scaled); }, "depth_scale"));
}

TEST(Rosbag, ReadsFromManyThreadsAtOnce) {
  const std::string bag = Fresh("threads") + "/seq.bag";
  WriteTumBag(TumFolder(), bag, "bz2");
  const auto read = Open("rosbag", bag);
  const auto folder = Open("tum", TumFolder());
  std::vector<std::thread> threads;
  std::atomic<int> wrong{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (size_t i = t; i < read->size(); i += 2) {
        if (cv::norm(read->Get(i).depth, folder->Get(i).depth, cv::NORM_INF) != 0.0) ++wrong;
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(wrong.load(), 0);
}

TEST(Rosbag, TheWorldWrittenAsBagsComesWithItsSurface) {
  synth::SynthOptions options;
  options.scenes = 2;
  options.frames = 4;
  options.format_scale = 0.1;
  const std::string root = Fresh("synth") + "/bags";
  synth::WriteSynthFormat("rosbag", options, root, true);
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(root)) {
    if (e.path().filename().string()[0] != '.') names.push_back(e.path().filename().string());  // .bbc-output: the marker
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"rgbd_dataset_freiburg3_synth_0000.bag", "rgbd_dataset_freiburg3_synth_0000.mesh.ply",
                                             "rgbd_dataset_freiburg3_synth_0001.bag", "rgbd_dataset_freiburg3_synth_0001.mesh.ply"}));
  const std::string bag = root + "/rgbd_dataset_freiburg3_synth_0001.bag";
  EXPECT_EQ(GroundTruthMeshOf(bag), root + "/rgbd_dataset_freiburg3_synth_0001.mesh.ply");
  EXPECT_EQ(GroundTruthMeshOf(TumFolder()), TumFolder() + "/mesh.ply");
  EXPECT_EQ(GroundTruthMeshOf(root + "/none.bag"), "");
  EXPECT_EQ(Open("rosbag", bag)->size(), 4u);
}

// A bag of our own making: `images` frames of 8x6 on the image topic with `encoding`, depth
// 16UC1 (millimetres) unless `depth` is false, camera_info unless `info` is false.
std::string CustomBag(const std::string& name, const std::string& encoding, bool depth, bool info) {
  const std::string path = Fresh(name) + "/custom.bag";
  rosbag::Bag bag;
  bag.open(path, rosbag::bagmode::Write);
  const BagTopics topics;
  for (uint32_t k = 0; k < 3; ++k) {
    const ros::Time stamp(1000 + k, 250000000);
    sensor_msgs::Image image;
    image.header.stamp = stamp;
    image.header.seq = k;
    image.width = 8;
    image.height = 6;
    image.encoding = encoding;
    const int channels = encoding == "mono8" ? 1 : encoding == "yuv422" ? 2 : 3;
    image.step = 8 * channels;
    for (uint32_t i = 0; i < image.step * image.height; ++i) image.data.push_back(static_cast<uint8_t>(i + k));
    bag.write(topics.image_topic, stamp, image);
    if (depth) {
      sensor_msgs::Image d;
      d.header.stamp = stamp;
      d.width = 8;
      d.height = 6;
      d.encoding = "16UC1";
      d.step = 16;
      for (uint32_t i = 0; i < 48; ++i) {
        const uint16_t mm = static_cast<uint16_t>(i == 0 ? 0 : 1000 + i);
        d.data.push_back(static_cast<uint8_t>(mm & 0xff));
        d.data.push_back(static_cast<uint8_t>(mm >> 8));
      }
      bag.write(topics.depth_topic, stamp, d);
    }
    if (info) {
      sensor_msgs::CameraInfo c;
      c.header.stamp = stamp;
      c.width = 8;
      c.height = 6;
      c.K = {7, 0, 3.5, 0, 7, 2.5, 0, 0, 1};
      bag.write(topics.camera_info_topic, stamp, c);
    }
  }
  bag.close();
  return path;
}

TEST(Rosbag, ReadsTheOtherEncodings) {
  // bgr8 colour, 16UC1 millimetres, no ground truth.
  const auto bgr = Open("rosbag", CustomBag("bgr", "bgr8", true, true));
  ASSERT_EQ(bgr->size(), 3u);
  const Frame f = bgr->Get(1);
  EXPECT_EQ(f.id, "1001.250000");
  EXPECT_EQ(f.image.type(), CV_8UC3);
  EXPECT_EQ(f.image.at<cv::Vec3b>(0, 0), cv::Vec3b(1, 2, 3));  // bytes as stored: B, G, R
  EXPECT_FLOAT_EQ(f.depth.at<float>(0, 1), 1.001f);
  EXPECT_EQ(f.depth.at<float>(0, 0), 0.0f);
  EXPECT_FALSE(f.T_cam_world.has_value());
  EXPECT_DOUBLE_EQ(f.camera.fx(), 7.0);
  // rgb8 is reordered to OpenCV's BGR.
  EXPECT_EQ(Open("rosbag", CustomBag("rgb", "rgb8", true, true))->Get(1).image.at<cv::Vec3b>(0, 0), cv::Vec3b(3, 2, 1));
  // mono8 without depth (EuRoC-like) and the camera from data.intrinsics.
  BagTopics mono;
  mono.depth_topic = "";
  mono.camera_info_topic = "";
  const auto grey = Open("rosbag", CustomBag("mono", "mono8", false, false), {6, 6, 4, 3}, mono);
  ASSERT_EQ(grey->size(), 3u);
  EXPECT_EQ(grey->Get(2).image.type(), CV_8UC1);
  EXPECT_TRUE(grey->Get(2).depth.empty());
  EXPECT_DOUBLE_EQ(grey->Get(2).camera.cx(), 4.0);
}

// EuRoC-like: grey images, no depth, no camera_info, the ground truth as PoseStamped on its
// own topic at 100 Hz (between the images: interpolated).
TEST(Rosbag, GroundTruthFromAPoseTopic) {
  const std::string path = Fresh("pose_topic") + "/poses.bag";
  {
    rosbag::Bag bag;
    bag.open(path, rosbag::bagmode::Write);
    for (uint32_t k = 0; k < 3; ++k) {
      sensor_msgs::Image image;
      image.header.stamp = ros::Time(2000 + k, 0);
      image.width = 4;
      image.height = 3;
      image.encoding = "mono8";
      image.step = 4;
      image.data.assign(12, 9);
      bag.write("/cam0/image_raw", image.header.stamp, image);
    }
    for (int i = 0; i <= 300; ++i) {  // x = t - 2000 m, identity rotation
      geometry_msgs::PoseStamped p;
      p.header.stamp = ros::Time(2000, 0) + ros::Duration(i * 0.01);
      p.pose.position.x = i * 0.01;
      p.pose.orientation.w = 1;
      bag.write("/vicon/pose", p.header.stamp, p);
    }
  }
  BagTopics euroc;
  euroc.image_topic = "/cam0/image_raw";
  euroc.depth_topic = "";
  euroc.camera_info_topic = "";
  euroc.pose_topic = "/vicon/pose";
  const auto set = Open("rosbag", path, {3, 3, 2, 1.5}, euroc);
  ASSERT_EQ(set->size(), 3u);
  const Frame f = set->Get(1);
  EXPECT_EQ(f.id, "2001.000000");
  ASSERT_TRUE(f.T_cam_world.has_value());
  // T_cam_world is the inverse of the camera's pose in the world: the world's origin at -x.
  EXPECT_NEAR(f.T_cam_world->translation().x(), -1.0, 1e-9);
  EXPECT_NEAR(f.T_cam_world->translation().norm(), 1.0, 1e-9);
}

template <class Fn>
void ExpectError(Fn fn, const std::string& part) {
  EXPECT_TRUE(testing_support::ThrowsErrorWith(fn, part));
}

TEST(Rosbag, BadBagsAreOneClearLineEach) {
  const std::string good = Fresh("bad") + "/good.bag";
  WriteTumBag(TumFolder(), good, "lz4");
  // Cut short (as by a copy that stopped): no index at its end.
  const std::string bytes = ReadFile(good);
  const std::string cut = Fresh("bad_cut") + "/cut.bag";
  WriteFileAtomic(cut, bytes.substr(0, bytes.size() / 2));
  ExpectError([&] { Open("rosbag", cut); }, cut + ": ");
  // Not a bag at all.
  const std::string junk = Fresh("bad_junk") + "/junk.bag";
  WriteFileAtomic(junk, "this is not a bag\n");
  ExpectError([&] { Open("rosbag", junk); }, junk + ": not a readable ROS 1 bag");
  ExpectError([&] { Open("rosbag", Fresh("bad_folder")); }, "not a file (expected a ROS 1 bag");
  // A topic that is not there: named with its key, and the topics the bag has.
  BagTopics wrong;
  wrong.image_topic = "/camera/image_raw";
  ExpectError([&] { Open("rosbag", good, {}, wrong); }, "no topic /camera/image_raw (data.bag.image_topic); the bag has /camera/depth/image (sensor_msgs/Image)");
  // A topic of another type.
  BagTopics typed;
  typed.image_topic = "/tf";
  ExpectError([&] { Open("rosbag", good, {}, typed); }, "topic /tf (data.bag.image_topic) carries tf2_msgs/TFMessage, expected sensor_msgs/Image");
  // An encoding the reader does not know.
  ExpectError([&] { Open("rosbag", CustomBag("yuv", "yuv422", true, true)); },
              "/camera/rgb/image_color at 1000.250000: encoding 'yuv422' is not read (images: rgb8, bgr8, mono8)");
  // No camera_info and no intrinsics; with intrinsics it reads.
  const std::string no_info = CustomBag("noinfo", "rgb8", true, false);
  ExpectError([&] { Open("rosbag", no_info); }, "no topic /camera/rgb/camera_info (data.bag.camera_info_topic) for the camera");
  EXPECT_EQ(Open("rosbag", no_info, {7, 7, 3.5, 2.5})->size(), 3u);
  // Every message is one line.
  try {
    Open("rosbag", no_info);
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace bbc
