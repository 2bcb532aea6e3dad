// rgbd: the dense fallback of a frame whose feature tracking failed (docs/design.md, "SLAM
// integration"): Open3D's RGB-D odometry (Steinbrücker et al.'s photometric term with Park
// et al.'s geometric one, "hybrid") aligns the frame to the previous one, from the
// constant-velocity prediction. Blurred or textureless frames have too few KLT tracks for
// PnP but still have depth and shading to align.

#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/pipelines/odometry/Odometry.h>
#include <open3d/utility/Logging.h>

#include <cmath>
#include <cstring>

#include "frontend/odometry_state.h"

namespace bbc {

using namespace frontend_internal;

namespace {

// A result further than this from the prediction is a wrong basin, not a fast camera (the
// prediction repeats the last frame-to-frame motion, a few cm and degrees at 30 Hz).
constexpr double kMaxJumpMetres = 0.10;
constexpr double kMaxJumpDeg = 10.0;
// The aligned depths must agree: of this frame's depth pixels that land in the previous
// frame with a depth there, at least this share within kAgreeRelative of it (a cut to
// another scene can converge near the prediction with its depths disagreeing).
constexpr double kMinAgreeing = 0.5;
constexpr double kAgreeRelative = 0.05;
// ... and at least this many of the sampled pixels must land (a share of a handful is noise).
constexpr int kMinLanded = 100;

// The share of `depth`'s pixels (every 4th row and column) that, moved by T_prev_cur, land
// on the previous depth within kAgreeRelative; 0 when fewer than kMinLanded land.
double AgreeingShare(const PinholeCamera& camera, const cv::Mat& depth, const cv::Mat& previous, const Pose& T_prev_cur) {
  int landed = 0, agree = 0;
  for (int v = 0; v < depth.rows; v += 4) {
    for (int u = 0; u < depth.cols; u += 4) {
      const float z = depth.at<float>(v, u);
      if (!(z > 0)) continue;
      const Eigen::Vector3d p = T_prev_cur * camera.Unproject(Eigen::Vector2d(u, v), z);
      if (!(p.z() > 0)) continue;
      const Eigen::Vector2d uv = camera.Project(p);
      const int pu = static_cast<int>(std::lround(uv.x())), pv = static_cast<int>(std::lround(uv.y()));
      if (pu < 0 || pv < 0 || pu >= previous.cols || pv >= previous.rows) continue;
      const float zp = previous.at<float>(pv, pu);
      if (!(zp > 0)) continue;
      ++landed;
      agree += std::abs(zp - p.z()) <= kAgreeRelative * zp;
    }
  }
  return landed < kMinLanded ? 0.0 : static_cast<double>(agree) / landed;
}

// A float image of the same size (gray scaled to [0, 1]; depth in metres, 0 = none).
open3d::geometry::Image ToOpen3d(const cv::Mat& image, double scale) {
  cv::Mat f;
  image.convertTo(f, CV_32F, scale);
  open3d::geometry::Image out;
  out.Prepare(f.cols, f.rows, 1, 4);
  for (int y = 0; y < f.rows; ++y) std::memcpy(out.data_.data() + y * f.cols * 4, f.ptr<float>(y), f.cols * 4);
  return out;
}

}  // namespace

void Odometry::Impl::RememberFrame(const cv::Mat& gray, const cv::Mat& depth, const Pose& T_cam_world) {
  if (!Rgbd() || !options.dense_fallback) return;
  previous_gray = gray.clone();
  previous_depth = depth.clone();
  previous_pose = T_cam_world;
  has_previous = true;
}

bool Odometry::Impl::DenseAlign(const cv::Mat& gray, const cv::Mat& depth, const Pose& prediction, Pose* T_cam_world) const {
  if (!has_previous) return false;
  open3d::geometry::RGBDImage source(ToOpen3d(gray, 1.0 / 255), ToOpen3d(depth, 1.0));
  open3d::geometry::RGBDImage target(ToOpen3d(previous_gray, 1.0 / 255), ToOpen3d(previous_depth, 1.0));
  const open3d::camera::PinholeCameraIntrinsic intrinsic(camera.width(), camera.height(), camera.fx(), camera.fy(),
                                                         camera.cx(), camera.cy());
  // Open3D's motion takes points of the source camera (this frame) into the target's (the
  // previous frame): T_prev_cur = T_prev_world · T_cur_world⁻¹.
  const Pose predicted_motion = previous_pose * prediction.Inverse();
  const open3d::pipelines::odometry::OdometryOption option({20, 10, 5}, /*depth_diff_max=*/0.07, options.min_depth,
                                                            options.max_depth);
  // A failed alignment is an answer here, not a warning for the user (Open3D prints one).
  struct Quiet {
    open3d::utility::VerbosityContextManager level{open3d::utility::VerbosityLevel::Error};
    Quiet() { level.Enter(); }
    ~Quiet() { level.Exit(); }
  } quiet;
  const auto [ok, motion, information] = open3d::pipelines::odometry::ComputeRGBDOdometry(
      source, target, intrinsic, predicted_motion.ToMatrix(),
      open3d::pipelines::odometry::RGBDOdometryJacobianFromHybridTerm(), option);
  (void)information;
  if (!ok || !motion.allFinite()) return false;
  const Pose aligned = Pose::FromMatrix(motion).Inverse() * previous_pose;
  if ((Centre(aligned) - Centre(prediction)).norm() > kMaxJumpMetres || RotationDeg(aligned, prediction) > kMaxJumpDeg) {
    return false;
  }
  if (AgreeingShare(camera, depth, previous_depth, previous_pose * aligned.Inverse()) < kMinAgreeing) return false;
  *T_cam_world = aligned;
  return true;
}

}  // namespace bbc
