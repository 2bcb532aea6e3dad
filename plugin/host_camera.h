#pragma once

// The host's camera as the plug-in takes it (docs/design.md, "The plug-in"): intrinsics and
// image size, OpenCV's lens distortion models, and optionally the camera's mounting on the
// host's body (a visual-inertial host keeps body poses). Inside, the mapper works in the
// undistorted pinhole camera of the same intrinsics: the sparse points and each keyframe's
// image are undistorted once, when the keyframe is added.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"

namespace bbc {

struct Distortion {
  enum class Kind {
    kNone,
    // OpenCV's plumb_bob / ROS's "plumb_bob", Kalibr's "radtan": k1, k2, p1, p2 and
    // optionally k3 (4 or 5 coefficients). x_d = x (1 + k1 r² + k2 r⁴ + k3 r⁶)
    // + 2 p1 x y + p2 (r² + 2 x²), y_d likewise, (x, y) the normalized pinhole coordinates.
    kRadialTangential,
    // OpenCV's fisheye / Kalibr's "equidistant": k1 … k4 (4 coefficients).
    // θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸), θ = atan(r), x_d = x θ_d / r.
    kEquidistant,
  };
  Kind kind = Kind::kNone;
  std::vector<double> coefficients;
  // "" when valid, else what is wrong (coefficient count, non-finite values).
  std::string Validate() const;
};

struct HostCamera {
  HostCamera() = default;
  // An undistorted pinhole camera whose poses are T_cam_world (implicit: what every earlier
  // host passed).
  HostCamera(const PinholeCamera& camera) : intrinsics(camera) {}  // NOLINT(runtime/explicit)
  // fx, fy, cx, cy and the size of the host's images (distorted ones when `distortion` is set).
  PinholeCamera intrinsics;
  Distortion distortion;
  // Unset: every pose the host passes (HostKeyframe::T_cam_world, SetPose, SetPoses, its pose
  // blocks) is T_cam_world. Set: they are the body's pose T_world_body (body to world), and
  // the camera sits at T_body_cam on the body: T_world_cam = T_world_body · T_body_cam.
  std::optional<Pose> T_body_cam;
  // "" when valid.
  std::string Validate() const;
};

// The undistortion of one HostCamera (the pinhole camera of the same intrinsics and size).
class Undistorter {
 public:
  explicit Undistorter(const HostCamera& camera);
  bool identity() const { return camera_.distortion.kind == Distortion::Kind::kNone; }
  // The normalized coordinates (x, y) (pinhole: z = 1) distorted by the lens model.
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalized) const;
  // A distorted pixel of the host's image → the undistorted pinhole's pixel (Gauss–Newton on
  // Distort, from the distorted point; std::nullopt when it does not converge, e.g. a pixel
  // outside the lens model's valid range).
  std::optional<Eigen::Vector2d> UndistortPixel(const Eigen::Vector2d& pixel) const;
  // The host's image (any type) as the undistorted pinhole sees it (bilinear; black outside).
  cv::Mat UndistortImage(const cv::Mat& image) const;
  // The pixels of the undistorted image that see the lens's image (CV_8U, 255 inside).
  const cv::Mat& valid() const { return valid_; }

 private:
  HostCamera camera_;
  cv::Mat map_x_, map_y_, valid_;
};

}  // namespace bbc
