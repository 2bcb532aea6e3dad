// The host's camera (plugin/host_camera.h): the lens models against OpenCV's own
// (cv::undistortPoints, cv::initUndistortRectifyMap, cv::fisheye), which the plug-in does not
// link; validation names what is wrong.

#include "plugin/host_camera.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/check.h"

namespace bbc {
namespace {

HostCamera Camera(Distortion::Kind kind, std::vector<double> coefficients) {
  HostCamera c(PinholeCamera(300, 310, 159.5, 121.0, 320, 240));
  c.distortion.kind = kind;
  c.distortion.coefficients = std::move(coefficients);
  return c;
}

cv::Matx33d K(const HostCamera& c) {
  return cv::Matx33d(c.intrinsics.fx(), 0, c.intrinsics.cx(), 0, c.intrinsics.fy(), c.intrinsics.cy(), 0, 0, 1);
}

TEST(HostCamera, UndistortedPixelsMatchOpenCv) {
  const HostCamera radtan = Camera(Distortion::Kind::kRadialTangential, {-0.28, 0.07, 0.0008, -0.0005, 0.01});
  const HostCamera fisheye = Camera(Distortion::Kind::kEquidistant, {0.02, -0.01, 0.004, -0.001});
  const Undistorter u_radtan(radtan), u_fisheye(fisheye);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> x(5, 315), y(5, 235);
  for (int i = 0; i < 200; ++i) {
    const cv::Point2d p(x(rng), y(rng));
    std::vector<cv::Point2d> in = {p}, cv_radtan, cv_fisheye;
    cv::undistortPoints(in, cv_radtan, K(radtan), radtan.distortion.coefficients, cv::noArray(), K(radtan));
    cv::fisheye::undistortPoints(in, cv_fisheye, K(fisheye), fisheye.distortion.coefficients, cv::noArray(), K(fisheye));
    const auto ours_radtan = u_radtan.UndistortPixel({p.x, p.y});
    const auto ours_fisheye = u_fisheye.UndistortPixel({p.x, p.y});
    ASSERT_TRUE(ours_radtan && ours_fisheye) << p;
    // OpenCV iterates a fixed number of times (radtan: 5 by default); ours converges.
    EXPECT_NEAR(ours_radtan->x(), cv_radtan[0].x, 0.05) << p;
    EXPECT_NEAR(ours_radtan->y(), cv_radtan[0].y, 0.05) << p;
    EXPECT_NEAR(ours_fisheye->x(), cv_fisheye[0].x, 1e-3) << p;
    EXPECT_NEAR(ours_fisheye->y(), cv_fisheye[0].y, 1e-3) << p;
    // Distorting it again gives the pixel back.
    const Eigen::Vector2d n((ours_radtan->x() - 159.5) / 300, (ours_radtan->y() - 121.0) / 310);
    const Eigen::Vector2d d = u_radtan.Distort(n);
    EXPECT_NEAR(300 * d.x() + 159.5, p.x, 1e-6);
    EXPECT_NEAR(310 * d.y() + 121.0, p.y, 1e-6);
  }
}

TEST(HostCamera, UndistortedImageMatchesOpenCvsRemap) {
  const HostCamera radtan = Camera(Distortion::Kind::kRadialTangential, {-0.28, 0.07, 0.0008, -0.0005});
  cv::Mat image(240, 320, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(image, image, cv::Size(7, 7), 2.0);
  const cv::Mat ours = Undistorter(radtan).UndistortImage(image);
  cv::Mat map_x, map_y, theirs;
  cv::initUndistortRectifyMap(K(radtan), radtan.distortion.coefficients, cv::noArray(), K(radtan), image.size(), CV_32FC1, map_x, map_y);
  cv::remap(image, theirs, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  cv::Mat difference;
  cv::absdiff(ours, theirs, difference);
  EXPECT_LE(cv::norm(difference, cv::NORM_INF), 2.0);
  // Pincushion distortion (k1 > 0): the corners of the undistorted image lie outside the
  // lens's picture; barrel distortion (k1 < 0) sees its whole picture.
  const Undistorter pincushion(Camera(Distortion::Kind::kRadialTangential, {0.2, 0, 0, 0}));
  EXPECT_EQ(pincushion.valid().at<uint8_t>(0, 0), 0);
  EXPECT_EQ(pincushion.valid().at<uint8_t>(120, 160), 255);
  EXPECT_EQ(cv::countNonZero(Undistorter(radtan).valid()), 320 * 240);
}

TEST(HostCamera, InvalidCamerasNameWhatIsWrong) {
  EXPECT_EQ(Camera(Distortion::Kind::kRadialTangential, {0.1, 0.2, 0.3}).Validate(),
            "distortion: radial-tangential takes 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got 3");
  EXPECT_EQ(Camera(Distortion::Kind::kEquidistant, {0.1, 0.2, 0.3, 0.4, 0.5}).Validate(),
            "distortion: equidistant takes 4 coefficients (k1 k2 k3 k4), got 5");
  EXPECT_EQ(Camera(Distortion::Kind::kEquidistant, {0.1, std::nan(""), 0.3, 0.4}).Validate(),
            "distortion: coefficient 2 = nan: must be finite and within ±1000");
  HostCamera c = Camera(Distortion::Kind::kNone, {});
  c.intrinsics = PinholeCamera(1e308, 1e308, 10, 10, 320, 240);
  EXPECT_EQ(c.Validate(), "camera: fx = 1e+308, fy = 1e+308: must be in (0, 1e6)");
  c.intrinsics = PinholeCamera(300, 300, 1e6, 10, 320, 240);
  EXPECT_EQ(c.Validate(), "camera: principal point (1e+06, 10) must lie inside the 320x240 image");
  EXPECT_THROW(Undistorter{c}, Error);
  EXPECT_EQ(Camera(Distortion::Kind::kNone, {}).Validate(), "");
}

}  // namespace
}  // namespace bbc
