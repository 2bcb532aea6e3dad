#include "common/camera.h"

#include <gtest/gtest.h>

#include "common/check.h"
#include "common/file_util.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

TEST(PinholeCamera, ProjectUnprojectRoundTrip) {
  const PinholeCamera camera(518.8, 519.4, 325.6, 253.7, 640, 480);
  for (const Eigen::Vector3d& point : {Eigen::Vector3d(0.3, -0.2, 2.0), Eigen::Vector3d(-1.5, 0.7, 4.2),
                                      Eigen::Vector3d(0, 0, 0.5)}) {
    const Eigen::Vector2d uv = camera.Project(point);
    EXPECT_LT((camera.Unproject(uv, point.z()) - point).norm(), 1e-12);
  }
  // The principal point is the image of the optical axis.
  EXPECT_LT((camera.Project({0, 0, 3}) - Eigen::Vector2d(325.6, 253.7)).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(camera.Ray({325.6, 253.7}).z(), 1.0);
}

TEST(PinholeCamera, ResizeFollowsPixelCentres) {
  const PinholeCamera camera(518.8, 519.4, 325.6, 253.7, 640, 480);
  const PinholeCamera half = camera.Resized(320, 240);
  EXPECT_EQ(half.width(), 320);
  EXPECT_EQ(half.height(), 240);
  const Eigen::Vector3d point(0.4, 0.1, 2.5);
  const Eigen::Vector2d full_uv = camera.Project(point);
  const Eigen::Vector2d half_uv = half.Project(point);
  // cv::resize maps pixel centre u to (u + 0.5) / 2 − 0.5.
  EXPECT_NEAR(half_uv.x(), (full_uv.x() + 0.5) * 0.5 - 0.5, 1e-9);
  EXPECT_NEAR(half_uv.y(), (full_uv.y() + 0.5) * 0.5 - 0.5, 1e-9);
  // Resizing back restores the camera.
  const PinholeCamera back = half.Resized(640, 480);
  EXPECT_NEAR(back.cx(), camera.cx(), 1e-9);
  EXPECT_NEAR(back.fy(), camera.fy(), 1e-9);
}

TEST(PinholeCamera, CropShiftsThePrincipalPoint) {
  const PinholeCamera camera(259.4, 259.7, 162.8, 126.8, 320, 240);
  const PinholeCamera crop = camera.Cropped(8, 6, 304, 228);  // the NYUv2 eval crop
  EXPECT_DOUBLE_EQ(crop.cx(), 154.8);
  EXPECT_DOUBLE_EQ(crop.cy(), 120.8);
  const Eigen::Vector3d point(0.1, 0.2, 1.5);
  EXPECT_LT((crop.Project(point) - (camera.Project(point) - Eigen::Vector2d(8, 6))).norm(), 1e-9);
  EXPECT_TRUE(ThrowsErrorWith([&] { camera.Cropped(100, 0, 304, 228); }, "crop (100, 0, 304×228) of a 320×240 image"));
}

TEST(PinholeCamera, ContainsUsesPixelCentres) {
  const PinholeCamera camera(100, 100, 31.5, 23.5, 64, 48);
  EXPECT_TRUE(camera.Contains({0, 0}));
  EXPECT_TRUE(camera.Contains({63, 47}));
  EXPECT_FALSE(camera.Contains({63.5, 10}));
  EXPECT_FALSE(camera.Contains({-0.1, 10}));
}

TEST(PinholeCamera, TextRoundTripAndErrors) {
  const PinholeCamera camera(518.8571, 519.4696, 325.5824, 253.7362, 640, 480);
  EXPECT_EQ(PinholeCamera::FromString(camera.ToString(), "test"), camera);
  try {
    PinholeCamera::FromString("518 519 325", "intrinsics.txt");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("intrinsics.txt"), std::string::npos);
  }
  EXPECT_TRUE(ThrowsErrorWith([&] { PinholeCamera::FromString("-5 5 1 1 10 10", "x"); },
                              "x: expected intrinsics 'fx fy cx cy width height', got '-5 5 1 1 10 10'"));
  EXPECT_TRUE(ThrowsErrorWith([&] { PinholeCamera(0, 1, 0, 0, 10, 10); }, "camera: fx = 0 (must be finite and > 0)"));
}

TEST(CameraFile, ReadsTheIntrinsicsAndTheDepthScaleAndNamesWhatIsWrong) {
  const std::string dir = testing_support::FreshDir("camera_file");
  const auto write = [&](const std::string& name, const std::string& text) {
    WriteFileAtomic(dir + "/" + name, text);
    return dir + "/" + name;
  };
  const CameraFile ok = ReadCameraFile(write("ok.yaml", "fx: 500\nfy: 501\ncx: 319.5\ncy: 239.5\nwidth: 640\nheight: 480\ndepth_scale: 1000\n"));
  EXPECT_EQ(ok.camera, PinholeCamera(500, 501, 319.5, 239.5, 640, 480));
  EXPECT_EQ(ok.depth_scale, 1000.0);
  EXPECT_EQ(ReadCameraFile(write("plain.yaml", "fx: 5\nfy: 5\ncx: 1\ncy: 1\nwidth: 3\nheight: 3\n")).depth_scale, 0.0);
  const std::string no_cy = write("no_cy.yaml", "fx: 5\nfy: 5\ncx: 1\nwidth: 3\nheight: 3\n");
  EXPECT_TRUE(ThrowsErrorWith([&] { ReadCameraFile(no_cy); }, no_cy + ": cy missing or not > 0"));
  const std::string bad_scale = write("scale.yaml", "fx: 5\nfy: 5\ncx: 1\ncy: 1\nwidth: 3\nheight: 3\ndepth_scale: -1\n");
  EXPECT_TRUE(ThrowsErrorWith([&] { ReadCameraFile(bad_scale); }, bad_scale + ": depth_scale = -1: must be in (0, 1e6] PNG units per metre (or absent)"));
  const std::string unknown = write("unknown.yaml", "fx: 5\nfy: 5\ncx: 1\ncy: 1\nwidth: 3\nheight: 3\nk1: 0.1\n");
  EXPECT_TRUE(ThrowsErrorWith([&] { ReadCameraFile(unknown); }, "k1"));
  EXPECT_TRUE(ThrowsErrorWith([&] { ReadCameraFile(dir + "/none.yaml"); }, dir + "/none.yaml: no such file"));
}

}  // namespace
}  // namespace bbc
