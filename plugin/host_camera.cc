// The host's camera (plugin/host_camera.h): lens models as OpenCV defines them (its
// undistortPoints / initUndistortRectifyMap and cv::fisheye, which plugin/host_camera_test.cc
// compares against), written here so that the plug-in needs OpenCV's core and imgproc only.

#include "plugin/host_camera.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "common/check.h"

namespace bbc {

std::string Distortion::Validate() const {
  std::ostringstream out;
  const size_t n = coefficients.size();
  switch (kind) {
    case Kind::kNone:
      if (n != 0) out << "distortion: 'none' takes no coefficients, got " << n;
      break;
    case Kind::kRadialTangential:
      if (n != 4 && n != 5) out << "distortion: radial-tangential takes 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got " << n;
      break;
    case Kind::kEquidistant:
      if (n != 4) out << "distortion: equidistant takes 4 coefficients (k1 k2 k3 k4), got " << n;
      break;
  }
  if (out.tellp() == 0) {
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(coefficients[i]) || std::abs(coefficients[i]) > 1e3) {
        out << "distortion: coefficient " << i + 1 << " = " << coefficients[i] << ": must be finite and within ±1000";
        break;
      }
    }
  }
  return out.str();
}

std::string HostCamera::Validate() const {
  const PinholeCamera& c = intrinsics;
  std::ostringstream out;
  if (c.width() <= 0 || c.height() <= 0 || c.width() > 16384 || c.height() > 16384) {
    out << "camera: size " << c.width() << "x" << c.height() << ": each side must be 1 … 16384";
  } else if (!(c.fx() > 0 && c.fy() > 0 && std::isfinite(c.fx()) && std::isfinite(c.fy()) && c.fx() < 1e6 && c.fy() < 1e6)) {
    out << "camera: fx = " << c.fx() << ", fy = " << c.fy() << ": must be in (0, 1e6)";
  } else if (!(std::isfinite(c.cx()) && std::isfinite(c.cy()) && c.cx() >= -0.5 && c.cy() >= -0.5 && c.cx() <= c.width() - 0.5 &&
               c.cy() <= c.height() - 0.5)) {
    out << "camera: principal point (" << c.cx() << ", " << c.cy() << ") must lie inside the " << c.width() << "x" << c.height()
        << " image";
  } else if (T_body_cam && !T_body_cam->IsFinite()) {
    out << "camera: T_body_cam is not finite";
  } else {
    return distortion.Validate();
  }
  return out.str();
}

Undistorter::Undistorter(const HostCamera& camera) : camera_(camera) {
  const std::string invalid = camera.Validate();
  if (!invalid.empty()) throw Error("HostCamera: " + invalid);
  const PinholeCamera& k = camera.intrinsics;
  valid_ = cv::Mat(k.height(), k.width(), CV_8U, cv::Scalar(255));
  if (identity()) return;
  map_x_.create(k.height(), k.width(), CV_32F);
  map_y_.create(k.height(), k.width(), CV_32F);
  for (int v = 0; v < k.height(); ++v) {
    for (int u = 0; u < k.width(); ++u) {
      const Eigen::Vector2d d = Distort(Eigen::Vector2d((u - k.cx()) / k.fx(), (v - k.cy()) / k.fy()));
      const double x = k.fx() * d.x() + k.cx(), y = k.fy() * d.y() + k.cy();
      map_x_.at<float>(v, u) = static_cast<float>(x);
      map_y_.at<float>(v, u) = static_cast<float>(y);
      valid_.at<uint8_t>(v, u) = std::isfinite(x) && std::isfinite(y) && x >= 0 && y >= 0 && x <= k.width() - 1 && y <= k.height() - 1
                                     ? 255
                                     : 0;
    }
  }
}

Eigen::Vector2d Undistorter::Distort(const Eigen::Vector2d& p) const {
  const std::vector<double>& c = camera_.distortion.coefficients;
  const double x = p.x(), y = p.y(), r2 = x * x + y * y;
  switch (camera_.distortion.kind) {
    case Distortion::Kind::kNone:
      return p;
    case Distortion::Kind::kRadialTangential: {
      const double k3 = c.size() > 4 ? c[4] : 0.0;
      const double radial = 1 + r2 * (c[0] + r2 * (c[1] + r2 * k3));
      return Eigen::Vector2d(x * radial + 2 * c[2] * x * y + c[3] * (r2 + 2 * x * x),
                             y * radial + c[2] * (r2 + 2 * y * y) + 2 * c[3] * x * y);
    }
    case Distortion::Kind::kEquidistant: {
      const double r = std::sqrt(r2);
      if (r < 1e-12) return p;
      const double theta = std::atan(r), t2 = theta * theta;
      const double theta_d = theta * (1 + t2 * (c[0] + t2 * (c[1] + t2 * (c[2] + t2 * c[3]))));
      return p * (theta_d / r);
    }
  }
  return p;
}

std::optional<Eigen::Vector2d> Undistorter::UndistortPixel(const Eigen::Vector2d& pixel) const {
  if (identity()) return pixel;
  const PinholeCamera& k = camera_.intrinsics;
  const Eigen::Vector2d target((pixel.x() - k.cx()) / k.fx(), (pixel.y() - k.cy()) / k.fy());
  Eigen::Vector2d x = target;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::Vector2d r = Distort(x) - target;
    if (!r.allFinite()) return std::nullopt;
    if (r.norm() < 1e-12) break;
    // The 2×2 Jacobian by central differences (the models are smooth where they are valid).
    Eigen::Matrix2d J;
    const double h = 1e-7;
    for (int i = 0; i < 2; ++i) {
      Eigen::Vector2d step = Eigen::Vector2d::Zero();
      step[i] = h;
      J.col(i) = (Distort(x + step) - Distort(x - step)) / (2 * h);
    }
    if (!(std::abs(J.determinant()) > 1e-12)) return std::nullopt;
    x -= J.inverse() * r;
  }
  if (!((Distort(x) - target).norm() < 1e-9)) return std::nullopt;
  return Eigen::Vector2d(k.fx() * x.x() + k.cx(), k.fy() * x.y() + k.cy());
}

cv::Mat Undistorter::UndistortImage(const cv::Mat& image) const {
  if (identity()) return image;
  BBC_CHECK(image.cols == camera_.intrinsics.width() && image.rows == camera_.intrinsics.height())
      << "UndistortImage: image " << image.cols << "x" << image.rows << " for a " << camera_.intrinsics.width() << "x"
      << camera_.intrinsics.height() << " camera";
  cv::Mat out;
  cv::remap(image, out, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace bbc
