// The two-view geometry of the front end (frontend/odometry_state.h).

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "frontend/odometry_state.h"

namespace bbc::frontend_internal {

Eigen::Vector3d Centre(const Pose& T_cam_world) { return -(T_cam_world.R().transpose() * T_cam_world.translation()); }

double RotationDeg(const Pose& a, const Pose& b) { return a.rotation().angularDistance(b.rotation()) * 180.0 / kPi; }

// From a 3×3 rotation and a 3×1 translation (CV_64F), x_cam = R x_world + t.
Pose PoseFromRt(const cv::Mat& R_cv, const cv::Mat& tvec) {
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = R_cv.at<double>(r, c);
  }
  return Pose(Eigen::Quaterniond(R), Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
}

Pose PoseFromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  return PoseFromRt(R_cv, tvec);
}

void PoseToRvecTvec(const Pose& T, cv::Mat* rvec, cv::Mat* tvec) {
  const Eigen::Matrix3d R = T.R();
  cv::Mat R_cv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R_cv.at<double>(r, c) = R(r, c);
  }
  cv::Rodrigues(R_cv, *rvec);
  *tvec = (cv::Mat_<double>(3, 1) << T.translation().x(), T.translation().y(), T.translation().z());
}

cv::Mat CameraMatrix(const PinholeCamera& camera) {
  cv::Mat K(3, 3, CV_64F);
  const Eigen::Matrix3d K_e = camera.K();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = K_e(r, c);
  }
  return K;
}

// Angle between the rays of two pixels, each in its own camera's frame (rotation ignored:
// what the initialization's parallax test needs before any pose is known), degrees.
double RayAngleDeg(const Eigen::Matrix3d& K_inv, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double c = (K_inv * a.homogeneous()).normalized().dot((K_inv * b.homogeneous()).normalized());
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / kPi;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Linear (DLT) triangulation from two views with T_cam_world poses, in world coordinates;
// nullopt when the homogeneous solution is at infinity.
std::optional<Eigen::Vector3d> Triangulate(const PinholeCamera& camera, const Pose& T1, const Eigen::Vector2d& uv1,
                                           const Pose& T2, const Eigen::Vector2d& uv2) {
  Eigen::Matrix<double, 3, 4> P1, P2;
  P1 << T1.R(), T1.translation();
  P2 << T2.R(), T2.translation();
  P1 = camera.K() * P1;
  P2 = camera.K() * P2;
  Eigen::Matrix4d A;
  A.row(0) = uv1.x() * P1.row(2) - P1.row(0);
  A.row(1) = uv1.y() * P1.row(2) - P1.row(1);
  A.row(2) = uv2.x() * P2.row(2) - P2.row(0);
  A.row(3) = uv2.y() * P2.row(2) - P2.row(1);
  // Rows scaled to unit norm: the conditioning then does not depend on the pixel scale.
  for (int r = 0; r < 4; ++r) A.row(r).normalize();
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X(3)) < 1e-12) return std::nullopt;
  const Eigen::Vector3d point = X.head<3>() / X(3);
  if (!point.allFinite()) return std::nullopt;
  return point;
}

}  // namespace bbc::frontend_internal
