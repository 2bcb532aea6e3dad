#include "common/camera.h"

#include <cmath>
#include <limits>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <utility>

#include "common/check.h"
#include "common/config.h"

namespace bbc {

PinholeCamera::PinholeCamera(double fx, double fy, double cx, double cy, int width, int height)
    : fx_(fx), fy_(fy), cx_(cx), cy_(cy), width_(width), height_(height) {
  if (!(std::isfinite(fx) && fx > 0)) BBC_THROW() << "camera: fx = " << fx << " (must be finite and > 0)";
  if (!(std::isfinite(fy) && fy > 0)) BBC_THROW() << "camera: fy = " << fy << " (must be finite and > 0)";
  if (!(std::isfinite(cx) && std::isfinite(cy)))
    BBC_THROW() << "camera: cx = " << cx << ", cy = " << cy << " (must be finite)";
  BBC_CHECK_GT(width, 0);
  BBC_CHECK_GT(height, 0);
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx_, 0, cx_, 0, fy_, cy_, 0, 0, 1;
  return k;
}

Eigen::Vector2d PinholeCamera::Project(const Eigen::Vector3d& point_in_cam) const {
  return {fx_ * point_in_cam.x() / point_in_cam.z() + cx_,
          fy_ * point_in_cam.y() / point_in_cam.z() + cy_};
}

Eigen::Vector3d PinholeCamera::Ray(const Eigen::Vector2d& uv) const {
  return {(uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_, 1.0};
}

Eigen::Vector3d PinholeCamera::Unproject(const Eigen::Vector2d& uv, double depth) const {
  return Ray(uv) * depth;
}

bool PinholeCamera::Contains(const Eigen::Vector2d& uv) const {
  return uv.x() >= 0 && uv.y() >= 0 && uv.x() <= width_ - 1 && uv.y() <= height_ - 1;
}

PinholeCamera PinholeCamera::Resized(int new_width, int new_height) const {
  BBC_CHECK_GT(new_width, 0);
  BBC_CHECK_GT(new_height, 0);
  const double sx = static_cast<double>(new_width) / width_;
  const double sy = static_cast<double>(new_height) / height_;
  return PinholeCamera(fx_ * sx, fy_ * sy, (cx_ + 0.5) * sx - 0.5, (cy_ + 0.5) * sy - 0.5,
                       new_width, new_height);
}

PinholeCamera PinholeCamera::Cropped(int x0, int y0, int w, int h) const {
  BBC_CHECK(x0 >= 0 && y0 >= 0 && w > 0 && h > 0 && x0 + w <= width_ && y0 + h <= height_)
      << "crop (" << x0 << ", " << y0 << ", " << w << "×" << h << ") of a " << width_ << "×"
      << height_ << " image";
  return PinholeCamera(fx_, fy_, cx_ - x0, cy_ - y0, w, h);
}

std::string PinholeCamera::ToString() const {
  std::ostringstream s;
  s << std::setprecision(17) << fx_ << " " << fy_ << " " << cx_ << " " << cy_ << " " << width_
    << " " << height_;
  return s.str();
}

PinholeCamera PinholeCamera::FromString(const std::string& text, const std::string& source) {
  std::istringstream s(text);
  double fx, fy, cx, cy;
  int w, h;
  if (!(s >> fx >> fy >> cx >> cy >> w >> h) || !(std::isfinite(fx) && fx > 0) ||
      !(std::isfinite(fy) && fy > 0) || w <= 0 || h <= 0) {
    BBC_THROW() << source << ": expected intrinsics 'fx fy cx cy width height', got '" << text
                << "'";
  }
  return PinholeCamera(fx, fy, cx, cy, w, h);
}

bool PinholeCamera::operator==(const PinholeCamera& o) const {
  return fx_ == o.fx_ && fy_ == o.fy_ && cx_ == o.cx_ && cy_ == o.cy_ && width_ == o.width_ &&
         height_ == o.height_;
}

CameraFile ReadCameraFile(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) BBC_THROW() << path << ": no such file";
  struct Fields {
    double fx = 0, fy = 0, cx = 0, cy = 0;
    int width = 0, height = 0;
    // NaN: absent (a 0 or negative value written in the file is refused, not taken for absent).
    double depth_scale = std::numeric_limits<double>::quiet_NaN();
  } f;
  LoadOptions(path, {}, VisitFn([&](OptionsVisitor& v) {
                v.Field("fx", f.fx);
                v.Field("fy", f.fy);
                v.Field("cx", f.cx);
                v.Field("cy", f.cy);
                v.Field("width", f.width);
                v.Field("height", f.height);
                v.Field("depth_scale", f.depth_scale);
              }));
  for (const auto& [key, value] : {std::pair<const char*, double>{"fx", f.fx}, {"fy", f.fy}, {"cx", f.cx}, {"cy", f.cy},
                                   {"width", f.width}, {"height", f.height}}) {
    if (!(value > 0)) BBC_THROW() << path << ": " << key << " missing or not > 0";
  }
  // Bounded, so that nothing downstream divides by or allocates from an absurd value.
  if (f.width > 16384 || f.height > 16384) {
    BBC_THROW() << path << ": width x height " << f.width << "x" << f.height << ": each must be 1 … 16384";
  }
  if (!(f.fx < 1e6 && f.fy < 1e6)) BBC_THROW() << path << ": fx = " << f.fx << ", fy = " << f.fy << ": must be in (0, 1e6) pixels";
  if (!(f.cx <= f.width - 0.5 && f.cy <= f.height - 0.5)) {
    BBC_THROW() << path << ": principal point (cx, cy) = (" << f.cx << ", " << f.cy << ") must lie inside the " << f.width << "x"
                << f.height << " image";
  }
  if (!std::isnan(f.depth_scale) && !(f.depth_scale > 0 && f.depth_scale <= 1e6)) {
    BBC_THROW() << path << ": depth_scale = " << f.depth_scale << ": must be in (0, 1e6] PNG units per metre (or absent)";
  }
  if (std::isnan(f.depth_scale)) f.depth_scale = 0;
  CameraFile file;
  try {
    file.camera = PinholeCamera(f.fx, f.fy, f.cx, f.cy, f.width, f.height);
  } catch (const Error& e) {
    BBC_THROW() << path << ": " << e.what();
  }
  file.depth_scale = f.depth_scale;
  return file;
}

}  // namespace bbc
