// PnP tracking of the front end (frontend/odometry.h): the constant-velocity prediction, PnP +
// RANSAC refined by Levenberg–Marquardt on the inliers, and the gt-pose outlier test.

#include <cmath>
#include <opencv2/calib3d.hpp>

#include "frontend/odometry_state.h"

namespace bbc {

using namespace frontend_internal;

Pose Odometry::Impl::Predict() const {
  if (recent.empty()) return Pose::Identity();
  if (recent.size() < 2) return recent.back();
  // T_c2_w = (T_c1_w T_c0_w⁻¹) T_c1_w.
  const Pose& a = recent[recent.size() - 2];
  const Pose& b = recent.back();
  return (b * a.Inverse()) * b;
}

// PnP + RANSAC on the tracks with map points; false when lost. Removes outlier tracks.
bool Odometry::Impl::SolvePose(const Pose& prediction, Pose* T_cam_world, int* inliers_out) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  std::vector<int64_t> ids;
  for (const Track& t : tracker.tracks()) {
    const auto it = point_of_track.find(t.id);
    if (it == point_of_track.end()) continue;
    const Eigen::Vector3d& p = points[it->second].position;
    object.emplace_back(p.x(), p.y(), p.z());
    image.emplace_back(t.uv.x(), t.uv.y());
    ids.push_back(t.id);
  }
  *inliers_out = 0;
  if (static_cast<int>(object.size()) < options.min_inliers) return false;
  const cv::Mat K = CameraMatrix(camera);
  cv::Mat rvec, tvec;
  PoseToRvecTvec(prediction, &rvec, &tvec);
  std::vector<int> inliers;
  const bool ok = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, /*useExtrinsicGuess=*/true,
                                     /*iterationsCount=*/100, static_cast<float>(options.ransac_px),
                                     /*confidence=*/0.999, inliers, cv::SOLVEPNP_ITERATIVE);
  if (!ok || static_cast<int>(inliers.size()) < options.min_inliers) return false;
  // Levenberg–Marquardt on the RANSAC inliers, then once more on the inliers of the
  // refined pose (tracks that slid by more than ransac_px drop out).
  std::vector<bool> is_inlier(object.size(), false);
  for (int i : inliers) is_inlier[i] = true;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<cv::Point3d> object_in;
    std::vector<cv::Point2d> image_in;
    for (size_t i = 0; i < object.size(); ++i) {
      if (!is_inlier[i]) continue;
      object_in.push_back(object[i]);
      image_in.push_back(image[i]);
    }
    if (static_cast<int>(object_in.size()) < options.min_inliers) return false;
    cv::solvePnPRefineLM(object_in, image_in, K, cv::noArray(), rvec, tvec);
    if (!cv::checkRange(rvec) || !cv::checkRange(tvec)) return false;
    if (pass == 1) break;
    std::vector<cv::Point2d> projected;
    cv::projectPoints(object, rvec, tvec, K, cv::noArray(), projected);
    for (size_t i = 0; i < object.size(); ++i) {
      const cv::Point2d d = projected[i] - image[i];
      is_inlier[i] = std::hypot(d.x, d.y) <= options.ransac_px;
    }
  }
  std::vector<int64_t> outliers;
  int count = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    if (is_inlier[i]) {
      ++count;
    } else {
      outliers.push_back(ids[i]);
    }
  }
  tracker.Remove(outliers);
  for (int64_t id : outliers) point_of_track.erase(id);
  *T_cam_world = PoseFromRvecTvec(rvec, tvec);
  *inliers_out = count;
  return true;
}

// gt-pose: drops the tracks whose point reprojects farther than ransac_px from them (a
// track that slid off its point); returns how many tracks with points remain.
int Odometry::Impl::DropOutlierTracks(const Pose& T_cam_world) {
  std::vector<int64_t> outliers;
  int kept = 0;
  for (const Track& t : tracker.tracks()) {
    const auto it = point_of_track.find(t.id);
    if (it == point_of_track.end()) continue;
    const Eigen::Vector3d in_cam = T_cam_world * points[it->second].position;
    if (in_cam.z() > 0 && (camera.Project(in_cam) - t.uv).norm() <= options.ransac_px) {
      ++kept;
    } else {
      outliers.push_back(t.id);
    }
  }
  tracker.Remove(outliers);
  for (int64_t id : outliers) point_of_track.erase(id);
  return kept;
}

}  // namespace bbc
