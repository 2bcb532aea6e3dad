#pragma once

// The pose parameter block of the SLAM factors (docs/design.md, "The SLAM maths"): T_cam_world as 7 doubles,
// translation (tx, ty, tz) then an Eigen quaternion (qx, qy, qz, qw), X_c = R X_w + t.
// Its manifold is Ceres's ProductManifold<EuclideanManifold<3>, EigenQuaternionManifold>
// (tangent: δt then δθ, 6), so every factor gives Jacobians w.r.t. the 7 ambient numbers
// and Ceres applies the manifold's PlusJacobian itself.

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include <Eigen/Core>

#include "common/pose.h"

namespace bbc {

inline constexpr int kPoseSize = 7;
inline constexpr int kPoseTangentSize = 6;

using PoseManifold = ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::EigenQuaternionManifold>;

// The manifold of a pose block; `new PoseManifold` for Problem::SetManifold (which owns it).
inline PoseManifold MakePoseManifold() { return PoseManifold(); }

// A pose as a block [t, q] and back (the quaternion is normalized on the way back).
void PoseToBlock(const Pose& T_cam_world, double* block);
Pose PoseFromBlock(const double* block);

// X_c = R(q) X_w + t for the block [t, q]. Off the unit sphere R(q) is the quadratic form
// (w² − |v|²) I + 2 v vᵀ + 2 w [v]× (= |q|² × the rotation of q/|q|), so the Jacobians are
// exact w.r.t. all 7 ambient numbers; on unit q it is the rotation. Outputs may be null.
Eigen::Vector3d TransformToCamera(const double* T_cam_world, const Eigen::Vector3d& point_in_world,
                                  Eigen::Matrix<double, 3, kPoseSize>* d_cam_d_pose = nullptr,
                                  Eigen::Matrix3d* d_cam_d_point = nullptr);

// X_w = R(q)ᵀ (X_c − t), the inverse of TransformToCamera for unit q.
Eigen::Vector3d TransformToWorld(const double* T_cam_world, const Eigen::Vector3d& point_in_cam,
                                 Eigen::Matrix<double, 3, kPoseSize>* d_world_d_pose = nullptr,
                                 Eigen::Matrix3d* d_world_d_point = nullptr);

// y ⊟ x on the pose manifold: [t_y − t_x, to_delta(±q_y q_x⁻¹)] with Ceres's
// to_delta([w; u]) = u/|u| atan2(|u|, w) and q_x⁻¹ the conjugate. The sign is chosen so that
// w ≥ 0 (q and −q are one rotation): this equals PoseManifold::Minus whenever Ceres's own
// result is the shorter one, and does not jump when a block's quaternion changes sign.
// `d_minus_d_y` (6×7) is the exact derivative w.r.t. y's ambient numbers; may be null.
Eigen::Matrix<double, kPoseTangentSize, 1> PoseMinus(
    const double* y, const double* x, Eigen::Matrix<double, kPoseTangentSize, kPoseSize>* d_minus_d_y = nullptr);

}  // namespace bbc
