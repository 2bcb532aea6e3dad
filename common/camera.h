#pragma once

// Pinhole camera without distortion. Pixels are (u = column, v = row) with pixel
// centres at integer coordinates, so the image spans [-0.5, width - 0.5] in u.

#include <Eigen/Core>
#include <string>

namespace bbc {

class PinholeCamera {
 public:
  PinholeCamera() = default;
  PinholeCamera(double fx, double fy, double cx, double cy, int width, int height);

  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  int width() const { return width_; }
  int height() const { return height_; }

  // 3×3 intrinsic matrix K.
  Eigen::Matrix3d K() const;

  // Projects a point in camera coordinates (z > 0) to pixel coordinates.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_cam) const;
  // d π / d point_in_cam, the projection Jacobian of every factor (docs/design.md, "The SLAM
  // maths"), at a point with z ≠ 0; inline for the factors' hot paths.
  Eigen::Matrix<double, 2, 3> ProjectionJacobian(const Eigen::Vector3d& point_in_cam) const {
    const double inv_z = 1.0 / point_in_cam.z();
    Eigen::Matrix<double, 2, 3> J;
    J << fx_ * inv_z, 0, -fx_ * point_in_cam.x() * inv_z * inv_z,  //
        0, fy_ * inv_z, -fy_ * point_in_cam.y() * inv_z * inv_z;
    return J;
  }
  // The point at `depth` (metres along z) behind pixel `uv`.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& uv, double depth) const;
  // The ray through `uv` with z = 1, so a hit at ray parameter t has depth t.
  Eigen::Vector3d Ray(const Eigen::Vector2d& uv) const;
  // Whether `uv` lies inside the image (pixel centres 0 … width − 1, 0 … height − 1).
  bool Contains(const Eigen::Vector2d& uv) const;

  // The camera of the image resized to new_width × new_height (any aspect change):
  // pixel centres map as u' = (u + 0.5)·sx − 0.5, the exact map for cv::resize.
  PinholeCamera Resized(int new_width, int new_height) const;
  // The camera of the sub-image with top-left pixel (x0, y0) and size w × h.
  PinholeCamera Cropped(int x0, int y0, int w, int h) const;

  // "fx fy cx cy width height".
  std::string ToString() const;
  // Parses ToString()'s format; throws bbc::Error naming `source` on bad input.
  static PinholeCamera FromString(const std::string& text, const std::string& source);

  bool operator==(const PinholeCamera& other) const;

 private:
  double fx_ = 1.0, fy_ = 1.0, cx_ = 0.0, cy_ = 0.0;
  int width_ = 0, height_ = 0;
};

// A camera file (YAML, `bbc slam --camera`): the intrinsics of a sequence whose format has
// none — keys fx, fy, cx, cy, width, height — and optionally depth_scale, the depth PNGs' units
// per metre (absent: 0, the format's own).
struct CameraFile {
  PinholeCamera camera;
  double depth_scale = 0;
};
// Reads and checks one; throws bbc::Error naming the file (and the key) when it is missing,
// has an unknown key, or a value is missing, not > 0 (depth_scale: negative).
CameraFile ReadCameraFile(const std::string& path);

}  // namespace bbc
