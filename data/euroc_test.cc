#include "data/euroc.h"
#include "data/synth_dataset.h"

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <tuple>

#include "common/check.h"
#include "common/file_util.h"
#include "common/pose.h"

namespace fs = std::filesystem;

namespace bbc {
namespace {

std::string Fresh(const std::string& name) { return testing_support::FreshDir("euroc_test_" + name, true); }

std::unique_ptr<Dataset> Open(const std::string& path) {
  DatasetOptions options;
  options.kind = "euroc";
  options.path = path;
  return OpenDataset(options);
}

// The shared check (tests/support/test_support.h), under this file's short name.
template <class Fn>
void ExpectError(Fn fn, const std::string& part) {
  EXPECT_TRUE(testing_support::ThrowsErrorWith(fn, part));
}

// Mean and 75th percentile of |a − b| without a 5 % border.
std::pair<double, int> AbsDifference(const cv::Mat& a, const cv::Mat& b) {
  const cv::Rect interior(a.cols / 20, a.rows / 20, a.cols * 9 / 10, a.rows * 9 / 10);
  cv::Mat diff;
  cv::absdiff(a(interior), b(interior), diff);
  std::vector<uint8_t> values(diff.begin<uint8_t>(), diff.end<uint8_t>());
  std::nth_element(values.begin(), values.begin() + values.size() * 3 / 4, values.end());
  return {cv::mean(diff)[0], values[values.size() * 3 / 4]};
}

TEST(Euroc, WriterReaderRoundTrip) {
  const std::string out = Fresh("roundtrip");
  synth::SynthOptions options;
  options.scenes = 1;
  options.frames = 4;
  options.format_scale = 0.25;
  options.image_noise = 0.0;
  synth::WriteSynthFormat("euroc", options, out, /*overwrite=*/true);
  const std::string mav0 = out + "/synth_0000/mav0";
  const std::string yaml = ReadFile(mav0 + "/cam0/sensor.yaml");
  EXPECT_EQ(yaml.rfind("# General sensor definitions.\nsensor_type: camera\n", 0), 0u) << yaml;
  EXPECT_NE(yaml.find("  data: [0.0148655429818, -0.999880929698, 0.00414029679422, "
                      "-0.0216401454975,\n"),
            std::string::npos)
      << yaml;
  EXPECT_NE(yaml.find("0.0, 0.0, 0.0, 1.0]\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, "
                      "1.76187114e-05]"),
            std::string::npos)
      << yaml;
  const std::string gt = ReadFile(mav0 + "/state_groundtruth_estimate0/data.csv");
  const size_t row_start = gt.find('\n') + 1;
  const std::string first_row = gt.substr(row_start, gt.find('\n', row_start) - row_start);
  EXPECT_EQ(std::count(first_row.begin(), first_row.end(), ','), 16) << first_row;

  const auto dataset = Open(out + "/synth_0000");
  ASSERT_EQ(dataset->size(), 4u);
  EXPECT_EQ(Open(mav0)->size(), 4u);
  const synth::SynthSequence seq(options, 0, 20.0);
  const PinholeCamera camera =
      synth::ScaledCamera(PinholeCamera(458.654, 457.296, 367.215, 248.375, 752, 480), 0.25);
  EXPECT_EQ(camera.width(), 188);
  for (int f = 0; f < 4; ++f) {
    const Frame frame = dataset->Get(f);
    const std::string stamp = std::to_string(1403636579763555584 + f * 50'000'000ll);
    EXPECT_EQ(frame.id, stamp);
    EXPECT_NEAR(frame.timestamp, 1403636579.763555584 + f * 0.05, 1e-6);
    EXPECT_TRUE(frame.depth.empty());
    ASSERT_EQ(frame.image.type(), CV_8UC1);
    EXPECT_NEAR(frame.camera.fx(), camera.fx(), 1e-9);
    EXPECT_NEAR(frame.camera.cy(), camera.cy(), 1e-9);
    ASSERT_TRUE(frame.T_cam_world.has_value());
    // Camera centre and rotation (T_cam_world's translation adds a lever arm).
    EXPECT_TRUE(frame.T_cam_world->Inverse().IsApprox(seq.path().PoseAt(f / 20.0).Inverse(), 1e-4))
        << f;

    const cv::Mat pinhole = ToGray(seq.Render(camera, f / 20.0, f).bgr);
    const cv::Mat distorted =
        cv::imread(mav0 + "/cam0/data/" + stamp + ".png", cv::IMREAD_UNCHANGED);
    ASSERT_EQ(distorted.type(), CV_8UC1);
    // The renderer aliases thin texture lines, which resampling smears: the mean stays
    // well above 0, most pixels match (≈ 4 vs. 13 grey levels at the 75th percentile).
    const auto [undistorted_mean, undistorted_p75] = AbsDifference(frame.image, pinhole);
    const auto [distorted_mean, distorted_p75] = AbsDifference(distorted, pinhole);
    EXPECT_LT(undistorted_mean, 0.7 * distorted_mean)
        << undistorted_mean << " vs. " << distorted_mean;
    EXPECT_LT(undistorted_p75, 0.5 * distorted_p75) << undistorted_p75 << " vs. " << distorted_p75;
  }
}

// T_BS: 90° about z, then (0.1, 0.2, 0.3).
Eigen::Matrix4d BodyFromCamera() {
  Eigen::Matrix4d m;
  m << 0, -1, 0, 0.1, 1, 0, 0, 0.2, 0, 0, 1, 0.3, 0, 0, 0, 1;
  return m;
}

const char* kSensorYaml =
    "# General sensor definitions.\nsensor_type: camera\ncomment: test\n"
    "T_BS:\n  cols: 4\n  rows: 4\n  data: [0.0, -1.0, 0.0, 0.1,\n         1.0, 0.0, 0.0, 0.2,\n"
    "         0.0, 0.0, 1.0, 0.3,\n         0.0, 0.0, 0.0, 1.0]\n"
    "rate_hz: 20\nresolution: [10, 6]\ncamera_model: pinhole\n"
    "intrinsics: [50.0, 51.0, 4.5, 2.5] #fu, fv, cu, cv\n"
    "distortion_model: radial-tangential\ndistortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n";

// A 10×6 sequence with two images at 2 ms and 1 s after the first ground-truth sample.
void WriteSequence(const std::string& mav0, const std::string& yaml = kSensorYaml) {
  CreateDirectories(mav0 + "/cam0/data");
  CreateDirectories(mav0 + "/state_groundtruth_estimate0");
  WriteFileAtomic(mav0 + "/cam0/sensor.yaml", yaml);
  WriteFileAtomic(mav0 + "/cam0/data.csv",
                  "#timestamp [ns],filename\r\n1000002000000,1000002000000.png\r\n"
                  "1001000000000,1001000000000.png\r\n");
  for (const char* name : {"1000002000000.png", "1001000000000.png"}) {
    cv::Mat image(6, 10, CV_8UC1);
    for (int y = 0; y < 6; ++y) {
      for (int x = 0; x < 10; ++x) image.at<uint8_t>(y, x) = static_cast<uint8_t>(20 * x + y);
    }
    ASSERT_TRUE(cv::imwrite(mav0 + "/cam0/data/" + name, image));
  }
  // q_RS in w, x, y, z order: 60° and 80° about x at 1000.000 s and 1000.004 s.
  std::ostringstream gt;
  gt << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
        "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad "
        "s^-1], "
        "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
        "b_a_RS_S_z [m s^-2]\n"
     << std::setprecision(12);
  for (const auto& [ns, x, degrees] :
       {std::tuple{1000000000000ll, 1.0, 60.0}, std::tuple{1000004000000ll, 1.2, 80.0}}) {
    const double half = degrees * M_PI / 360;
    gt << ns << "," << x << ",2,3," << std::cos(half) << "," << std::sin(half)
       << ",0,0,0.1,0,0,0,0,0,0,0,0\n";
  }
  WriteFileAtomic(mav0 + "/state_groundtruth_estimate0/data.csv", gt.str());
}

TEST(Euroc, ReadsAHandBuiltSequence) {
  const std::string mav0 = Fresh("hand") + "/mav0";
  WriteSequence(mav0);
  const auto dataset = Open(mav0);
  ASSERT_EQ(dataset->size(), 2u);
  const Frame frame = dataset->Get(0);
  EXPECT_EQ(frame.id, "1000002000000");
  EXPECT_DOUBLE_EQ(frame.timestamp, 1000.002);
  EXPECT_EQ(frame.camera, PinholeCamera(50, 51, 4.5, 2.5, 10, 6));
  ASSERT_EQ(frame.image.size(), cv::Size(10, 6));
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 10; ++x)
      EXPECT_EQ(frame.image.at<uint8_t>(y, x), 20 * x + y) << x << "," << y;
  }
  // Half way: 70° about x at (1.1, 2, 3).
  Eigen::Matrix4d T_world_body = Eigen::Matrix4d::Identity();
  T_world_body.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(70 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T_world_body.topRightCorner<3, 1>() = Eigen::Vector3d(1.1, 2, 3);
  const Eigen::Matrix4d T_cam_world = (T_world_body * BodyFromCamera()).inverse();
  ASSERT_TRUE(frame.T_cam_world.has_value());
  EXPECT_LT((frame.T_cam_world->ToMatrix() - T_cam_world).norm(), 1e-9)
      << frame.T_cam_world->ToMatrix();
  EXPECT_FALSE(dataset->Get(1).T_cam_world.has_value()) << "1 s from the ground truth";
}

TEST(Euroc, ErrorsNameTheFile) {
  const std::string root = Fresh("errors");
  ExpectError([&] { Open(root); }, root + ": not a EuRoC sequence");
  const std::string mav0 = root + "/mav0";
  const std::string yaml = mav0 + "/cam0/sensor.yaml";
  std::string text = kSensorYaml;
  WriteSequence(
      mav0, text.replace(text.find("intrinsics: [50.0, 51.0, 4.5, 2.5]"), 34, "intrinsics: [1, 2"));
  ExpectError([&] { Open(root); }, yaml);
  text = kSensorYaml;
  WriteSequence(mav0, text.replace(text.find("intrinsics:"), 11, "intrinsic:"));
  ExpectError([&] { Open(root); }, yaml + ": 'intrinsics'");
  text = kSensorYaml;
  WriteSequence(mav0, text.replace(text.find("pinhole"), 7, "omni"));
  ExpectError([&] { Open(root); }, "camera_model 'omni'");
  text = kSensorYaml;
  WriteSequence(mav0, text.replace(text.find("0.0, -1.0"), 9, "0.0, -2.0"));
  ExpectError([&] { Open(root); }, yaml + ": T_BS is not a rigid transform");

  WriteSequence(mav0);
  WriteFileAtomic(mav0 + "/cam0/data.csv", "#timestamp [ns],filename\n12x,a.png\n");
  ExpectError([&] { Open(root); }, mav0 + "/cam0/data.csv:2");
  WriteSequence(mav0);
  WriteFileAtomic(mav0 + "/state_groundtruth_estimate0/data.csv", "#timestamp\n1,2,3\n");
  ExpectError([&] { Open(root); }, mav0 + "/state_groundtruth_estimate0/data.csv:2");
  WriteSequence(mav0);
  fs::remove(mav0 + "/cam0/data/1001000000000.png");
  ExpectError([&] { Open(root)->Get(1); }, "1001000000000.png");
  fs::remove(mav0 + "/cam0/data.csv");
  ExpectError([&] { Open(root); }, mav0 + "/cam0/data.csv");
}

}  // namespace
}  // namespace bbc
