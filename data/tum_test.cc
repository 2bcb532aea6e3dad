#include "data/synth_dataset.h"
#include "data/tum.h"

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "common/check.h"
#include "common/file_util.h"
#include "common/pose.h"
#include "imageio/image_io.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

std::string Fresh(const std::string& name) { return testing_support::FreshDir("tum_test_" + name, true); }

// Writes rgb.txt / depth.txt (and groundtruth.txt when given) and, for every listed file, an
// image: rgb B = 10x, G = 10y + 100, R = 250 − k; depth (uint16) 1000k + 100x + 7y, where k
// counts the files of the list from 1.
void WriteSequence(const std::string& dir, const std::string& rgb, const std::string& depth,
                   const std::string& gt, cv::Size size = {12, 8}) {
  CreateDirectories(dir + "/rgb");
  CreateDirectories(dir + "/depth");
  WriteFileAtomic(dir + "/rgb.txt", rgb);
  WriteFileAtomic(dir + "/depth.txt", depth);
  if (!gt.empty()) WriteFileAtomic(dir + "/groundtruth.txt", gt);
  for (const bool is_depth : {false, true}) {
    std::istringstream lines(is_depth ? depth : rgb);
    std::string line, stamp, file;
    for (int k = 1; std::getline(lines, line);) {
      std::istringstream s(line);
      if (!(s >> stamp >> file) || stamp[0] == '#') continue;
      cv::Mat image(size, is_depth ? CV_16UC1 : CV_8UC3);
      for (int y = 0; y < size.height; ++y) {
        for (int x = 0; x < size.width; ++x) {
          if (is_depth) {
            image.at<uint16_t>(y, x) = static_cast<uint16_t>(1000 * k + 100 * x + 7 * y);
          } else {
            image.at<cv::Vec3b>(y, x) = cv::Vec3b(10 * x, 10 * y + 100, 250 - k);
          }
        }
      }
      ASSERT_TRUE(cv::imwrite(dir + "/" + file, image)) << file;
      ++k;
    }
  }
}

std::unique_ptr<Dataset> Open(const std::string& path, const std::vector<double>& intrinsics = {}) {
  DatasetOptions options;
  options.kind = "tum";
  options.path = path;
  options.intrinsics = intrinsics;
  return OpenDataset(options);
}

// The shared check (tests/support/test_support.h), under this file's short name.
template <class Fn>
void ExpectError(Fn fn, const std::string& part) {
  EXPECT_TRUE(testing_support::ThrowsErrorWith(fn, part));
}

// The exact microsecond count of a TUM stamp.
int64_t Micros(double stamp) { return std::llround(stamp * 1e6); }

TEST(Tum, WriterReaderRoundTrip) {
  const std::string out = Fresh("roundtrip");
  synth::SynthOptions options;
  options.scenes = 1;
  options.frames = 22;
  options.format_scale = 0.1;
  // Without the fast-motion bursts, linear interpolation of the 100 Hz ground truth is
  // within 1e-5 m and 3e-5 rad of the path.
  options.fast_motion_share = 0.0;
  synth::WriteSynthFormat("tum", options, out, /*overwrite=*/true);
  const std::string dir = out + "/rgbd_dataset_freiburg3_synth_0000";
  std::vector<int64_t> depth_us;
  std::ifstream depth_list(dir + "/depth.txt");
  std::string line;
  std::getline(depth_list, line);
  EXPECT_EQ(line, "# depth maps");
  for (double stamp; std::getline(depth_list, line);) {
    if (line[0] != '#' && std::istringstream(line) >> stamp) depth_us.push_back(Micros(stamp));
  }
  const size_t dropped = options.frames - depth_us.size();
  EXPECT_GE(dropped, 1u);
  const std::string header =
      "# color images\n# file: 'rgbd_dataset_freiburg3_synth_0000.bag'\n# timestamp filename\n";
  EXPECT_EQ(ReadFile(dir + "/rgb.txt").substr(0, header.size()), header);

  const auto dataset = Open(dir);
  ASSERT_EQ(dataset->size(), options.frames - dropped);
  EXPECT_EQ(dataset->skipped(), dropped);
  const synth::SynthSequence seq(options, 0, 30.0);
  const PinholeCamera camera =
      synth::ScaledCamera(PinholeCamera(535.4, 539.2, 320.1, 247.6, 640, 480), 0.1);
  const int64_t start_us = 1305031100'000000;
  for (size_t i = 0; i < dataset->size(); ++i) {
    const Frame frame = dataset->Get(i);
    const int64_t rgb_us = Micros(frame.timestamp);
    const double time = (rgb_us - start_us) * 1e-6;
    const int f = static_cast<int>(std::lround(time * 30));
    EXPECT_EQ(frame.id, dataset->FrameId(i));
    EXPECT_NEAR(std::stod(frame.id), frame.timestamp, 1e-9);
    EXPECT_NEAR(time, f / 30.0, 0.0021);
    EXPECT_EQ(frame.camera, camera);
    ASSERT_TRUE(frame.T_cam_world.has_value()) << frame.id;
    EXPECT_TRUE(frame.T_cam_world->Inverse().IsApprox(seq.path().PoseAt(time).Inverse(), 1e-4))
        << frame.id;
    EXPECT_EQ(cv::norm(frame.image, seq.Render(camera, time, f).bgr, cv::NORM_INF), 0.0);

    int64_t nearest = depth_us[0];
    for (int64_t d : depth_us)
      nearest = std::abs(d - rgb_us) < std::abs(nearest - rgb_us) ? d : nearest;
    EXPECT_NE(nearest, rgb_us);
    EXPECT_LE(std::abs(nearest - rgb_us), 15000);
    const cv::Mat rendered = seq.Render(camera, (nearest - start_us) * 1e-6, f).depth;
    int valid = 0;
    for (int y = 0; y < rendered.rows; ++y) {
      for (int x = 0; x < rendered.cols; ++x) {
        const float expected = rendered.at<float>(y, x);
        if (!(expected > 0)) continue;
        ++valid;
        ASSERT_NEAR(frame.depth.at<float>(y, x), expected, 2e-4)
            << frame.id << " " << x << "," << y;
      }
    }
    EXPECT_GT(valid, rendered.rows * rendered.cols / 2);
  }
}

TEST(Tum, AssociatesGreedilyByTimeDifference) {
  const std::string dir = Fresh("assoc") + "/rgbd_dataset_freiburg3_assoc";
  // Taking the nearest free depth map in rgb order would give a↔x and leave b without one;
  // associate.py first takes the closest pair b↔x, then a↔y. c has nothing within 0.02 s.
  WriteSequence(dir,
                "# color images\n# timestamp filename\n1.000000 rgb/a.png\n1.010000 rgb/b.png\n"
                "# a comment between entries\n\n2.000000 rgb/c.png\n",
                "# depth maps\n0.985000 depth/y.png\n1.008000 depth/x.png\n2.030000 depth/z.png\n",
                "", cv::Size(640, 480));
  const auto dataset = Open(dir);
  ASSERT_EQ(dataset->size(), 2u);
  EXPECT_EQ(dataset->skipped(), 1u);
  EXPECT_EQ(dataset->FrameId(0), "1.000000");
  EXPECT_EQ(dataset->FrameId(1), "1.010000");
  const Frame a = dataset->Get(0), b = dataset->Get(1);
  EXPECT_FLOAT_EQ(a.depth.at<float>(0, 0), 1000 / 5000.0f);  // y, the first depth map
  EXPECT_FLOAT_EQ(b.depth.at<float>(0, 0), 2000 / 5000.0f);  // x
  EXPECT_EQ(a.image.at<cv::Vec3b>(0, 0)[2], 249);
  EXPECT_EQ(b.image.at<cv::Vec3b>(0, 0)[2], 248);
  EXPECT_FALSE(a.T_cam_world.has_value()) << "no groundtruth.txt: no poses";
  EXPECT_EQ(a.camera, PinholeCamera(535.4, 539.2, 320.1, 247.6, 640, 480));

  DatasetOptions test;
  test.kind = "tum";
  test.path = dir;
  test.split = "test";
  test.test_every = 2;
  const auto split = OpenDataset(test);
  ASSERT_EQ(split->size(), 1u);
  EXPECT_EQ(split->FrameId(0), "1.010000");
}

TEST(Tum, InterpolatesGroundTruth) {
  const std::string dir = Fresh("gt") + "/rgbd_dataset_freiburg3_gt";
  // T_world_cam(t): constant-rate rotation about a fixed axis, constant velocity, which
  // linear interpolation and slerp reproduce exactly.
  const auto T_world_cam = [](double t) {
    const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
    const Eigen::Quaterniond q(Eigen::AngleAxisd(2.0 * (t - 1.0), axis));
    return Pose(q, Eigen::Vector3d(0.5 + 0.3 * (t - 1), -0.2 + 0.1 * (t - 1), 1.0 - 0.4 * (t - 1)));
  };
  std::string gt = "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  for (double t : {0.995, 1.005, 1.015, 1.1}) gt += ToTumLine({t, T_world_cam(t).Inverse()}) + "\n";
  WriteSequence(dir,
                "1.000000 rgb/a.png\n1.010000 rgb/b.png\n1.030000 rgb/c.png\n1.500000 rgb/d.png\n",
                "1.001 depth/a.png\n1.011 depth/b.png\n1.031 depth/c.png\n1.501 depth/d.png\n", gt);
  const auto dataset = Open(dir);
  ASSERT_EQ(dataset->size(), 4u);
  const auto pose = [&](size_t i) { return dataset->Get(i).T_cam_world; };
  ASSERT_TRUE(pose(0) && pose(1) && pose(2));
  EXPECT_TRUE(pose(0)->IsApprox(T_world_cam(1.000).Inverse(), 1e-6));
  EXPECT_TRUE(pose(1)->IsApprox(T_world_cam(1.010).Inverse(), 1e-6));
  // 1.1 is 0.07 s away: the nearest sample within 0.02 s, 1.015, is used.
  EXPECT_TRUE(pose(2)->IsApprox(T_world_cam(1.015).Inverse(), 1e-6));
  EXPECT_FALSE(pose(2)->IsApprox(T_world_cam(1.030).Inverse(), 1e-3));
  EXPECT_FALSE(pose(3).has_value());
  EXPECT_DOUBLE_EQ(dataset->Get(0).timestamp, 1.0);
}

TEST(Tum, ReadsImagesAndDepthPixelByPixel) {
  const std::string dir = Fresh("pixels") + "/rgbd_dataset_freiburg3_pixels";
  WriteSequence(dir, "5.0 rgb/a.png\n", "5.0 depth/a.png\n", "");
  const Frame frame = Open(dir)->Get(0);
  ASSERT_EQ(frame.image.type(), CV_8UC3);
  ASSERT_EQ(frame.image.size(), cv::Size(12, 8));
  ASSERT_EQ(frame.depth.type(), CV_32FC1);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 12; ++x) {
      EXPECT_EQ(frame.image.at<cv::Vec3b>(y, x), cv::Vec3b(10 * x, 10 * y + 100, 249))
          << x << "," << y;
      EXPECT_FLOAT_EQ(frame.depth.at<float>(y, x), (1000 + 100 * x + 7 * y) / 5000.0f)
          << x << "," << y;
    }
  }
  EXPECT_EQ(frame.camera, PinholeCamera(535.4, 539.2, 320.1, 247.6, 640, 480).Resized(12, 8));
  EXPECT_EQ(Open(dir, {100, 101, 5.5, 3.5})->Get(0).camera, PinholeCamera(100, 101, 5.5, 3.5, 12, 8));
}

// data.depth_scale: a sensor writing millimetres in the TUM layout; only tum takes one.
TEST(Tum, DepthScaleOverridesTheFormatsFiveThousand) {
  const std::string dir = Fresh("scale") + "/rgbd_dataset_freiburg3_scale";
  WriteSequence(dir, "5.0 rgb/a.png\n", "5.0 depth/a.png\n", "");
  DatasetOptions options;
  options.kind = "tum";
  options.path = dir;
  options.depth_scale = 1000;
  EXPECT_EQ(options.Validate(), "");
  const Frame frame = OpenDataset(options)->Get(0);
  EXPECT_FLOAT_EQ(frame.depth.at<float>(2, 3), (1000 + 300 + 14) / 1000.0f);
  EXPECT_NE(OpenDataset(options)->Identity(), Open(dir)->Identity());
  options.kind = "scannet-frames";
  EXPECT_EQ(options.Validate(), "depth_scale = 1000: only the tum reader takes one (the other formats carry theirs)");
  options.kind = "tum";
  options.depth_scale = -1;
  EXPECT_EQ(options.Validate(), "depth_scale = -1: must be >= 0 (0 = the format's)");
}

TEST(Tum, ErrorsNameTheFileAndLine) {
  const std::string root = Fresh("errors");
  const std::string dir = root + "/rgbd_dataset_freiburg1_bad";
  WriteSequence(dir, "# color\n1.0 rgb/a.png\n1.1\n", "1.0 depth/a.png\n", "");
  ExpectError([&] { Open(dir); }, "rgb.txt:3");

  WriteSequence(dir, "1.0 rgb/a.png\n", "1.0 depth/a.png\nabc depth/b.png\n", "");
  ExpectError([&] { Open(dir); }, "depth.txt:2");

  WriteSequence(dir, "1.0 rgb/a.png\n", "1.0 depth/a.png\n", "# gt\n1.0 0 0 0 0 0 0\n");
  ExpectError([&] { Open(dir); }, "groundtruth.txt:2");

  fs::remove(dir + "/groundtruth.txt");
  WriteFileAtomic(dir + "/rgb.txt", "1.0 rgb/missing.png\n");
  const auto dataset = Open(dir);
  ExpectError([&] { dataset->Get(0); }, "rgb/missing.png");

  fs::remove(dir + "/depth.txt");
  ExpectError([&] { Open(dir); }, dir + "/depth.txt");

  const std::string unknown = root + "/my_sequence";
  WriteSequence(unknown, "1.0 rgb/a.png\n", "1.0 depth/a.png\n", "");
  ExpectError([&] { Open(unknown); }, "give it: data.intrinsics = [fx, fy, cx, cy] (bbc train / eval / data), --camera camera.yaml (bbc slam)");
  EXPECT_EQ(Open(unknown, {50, 50, 5.5, 3.5})->size(), 1u);
  ExpectError([&] { Open(unknown, {50, 50}); }, "data.intrinsics");
}

TEST(Tum, Freiburg1ImagesAreUndistorted) {
  const std::string dir = Fresh("undistort") + "/rgbd_dataset_freiburg1_desk";
  fs::create_directories(dir + "/rgb");
  fs::create_directories(dir + "/depth");
  cv::Mat image(480, 640, CV_8UC3);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) image.at<cv::Vec3b>(y, x) = ((x / 20 + y / 20) % 2) ? cv::Vec3b(255, 255, 255) : cv::Vec3b(0, 0, 0);
  cv::imwrite(dir + "/rgb/1.000000.png", image);
  cv::imwrite(dir + "/depth/1.001000.png", cv::Mat(480, 640, CV_16UC1, cv::Scalar(10000)));
  std::ofstream(dir + "/rgb.txt") << "1.000000 rgb/1.000000.png\n";
  std::ofstream(dir + "/depth.txt") << "1.001000 depth/1.001000.png\n";
  DatasetOptions d;
  d.kind = "tum";
  d.path = dir;
  const Frame frame = OpenDataset(d)->Get(0);
  EXPECT_EQ(frame.camera, PinholeCamera(517.3, 516.5, 318.6, 255.3, 640, 480));
  // Near the principal point the image hardly moves; in the corners it does.
  const cv::Rect centre(300, 235, 40, 40), corner(0, 0, 60, 60);
  EXPECT_LT(cv::norm(frame.image(centre), image(centre), cv::NORM_L1) / (40 * 40 * 3), 40.0);
  EXPECT_GT(cv::norm(frame.image(corner), image(corner), cv::NORM_L1) / (60 * 60 * 3), 60.0);
  EXPECT_FLOAT_EQ(frame.depth.at<float>(255, 318), 2.0f);
}

}  // namespace
}  // namespace bbc
