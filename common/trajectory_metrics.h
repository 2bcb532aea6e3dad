#pragma once

// Trajectory alignment and error (docs/design.md, "SLAM integration"): Umeyama's closed-form
// least-squares similarity between point sets, and the absolute pose error (APE) as evo
// defines it: the RMSE of the translation part of the aligned poses' differences.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "common/pose.h"

namespace bbc {

// x_dst ≈ scale · R x_src + t.
struct Similarity {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return scale * (R * x) + t; }
};

// Umeyama (1991) on corresponding columns; with_scale false gives the rigid (SE(3)) fit.
// Throws bbc::Error when the sets differ in size or hold fewer than 3 points (1 without
// rotation freedom is not handled: 3 are needed).
Similarity Umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                   bool with_scale);

struct ApeResult {
  // The alignment applied to the estimate (estimate → ground truth).
  Similarity alignment;
  double rmse = 0.0, mean = 0.0, max = 0.0;
  int poses = 0;
  // Length of the ground-truth path (sum of consecutive centre distances), metres.
  double path_length = 0.0;
};

// APE of camera centres: estimate[i] and ground_truth[i] are T_cam_world of the same frame;
// the centres are aligned by Umeyama (Sim(3) with with_scale, else SE(3)), then
// rmse = sqrt(mean |c_gt − S c_est|²). Throws bbc::Error as Umeyama does.
ApeResult ComputeApe(const std::vector<Pose>& estimate, const std::vector<Pose>& ground_truth, bool with_scale);

// The pose T_cam_world of an estimated camera after the alignment S (estimate → ground
// truth) is applied to the world: the rotation part of S's scale-free motion, centre S c.
Pose AlignPose(const Similarity& alignment, const Pose& T_cam_world);

}  // namespace bbc
