#pragma once

// The factors of the depth-weight optimizer (slam/optimizer.h) on map points and camera
// centres, beside the depth factors of slam/factors.h: the reprojection factor of GBA with
// points (also used by the front end's local BA), the point prior that holds the metric
// scale, and the optional scale anchor. None is among the paper's factors (its Eq. (9)–(12));
// why GBA needs them: docs/design.md, "SLAM side".
// Analytic Jacobians w.r.t. the ambient parameters (a pose block has 7, see pose_manifold.h).

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <vector>

#include "common/camera.h"

namespace bbc {

// Nearest depth (metres, along the optical axis) the optimizer accepts for a point in a
// camera or a sampled depth; ReprojectionFactor switches off for a point closer than this.
inline constexpr double kMinPointDepth = 1e-3;

// Reprojection factor r = (π(T_cam_world X) − observed) / sigma_px, analytic Jacobians.
// Blocks: T_cam_world [7], point_in_world [3]. A point closer than kMinPointDepth along the
// optical axis (or behind the camera) gives residuals 0 and zero Jacobians.
class ReprojectionFactor : public ceres::CostFunction {
 public:
  ReprojectionFactor(const PinholeCamera& camera, const Eigen::Vector2d& observed, double sigma_px);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  PinholeCamera camera_;
  Eigen::Vector2d observed_;
  double sigma_px_;
};

// Sensor depth factor r = (z − d) / σ(d), σ(d) = sigma_at_1m · d²: the depth z of a map point
// in a keyframe's camera against the depth d an RGB-D sensor measured at its observation (the
// axial noise of a structured-light sensor grows with d², docs/design.md "SLAM side"). With
// the reprojection factor of the same view it is an RGB-D observation, as a stereo one is
// (u, v, u_right); in rgbd it keeps GBA's points and poses on the sensor's metric depth.
// Blocks: T_cam_world [7], point_in_world [3]. A point closer than kMinPointDepth (or behind
// the camera) gives residual 0 and zero Jacobians.
class SensorDepthFactor : public ceres::CostFunction {
 public:
  SensorDepthFactor(double depth, double sigma_at_1m);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  double sigma() const { return sigma_; }

 private:
  double depth_, sigma_;
};

// Scale anchor r_k = (|c_k − c_0| − d_k) / sigma, k = 1 … K−1, over the camera centres
// c = −Rᵀt of K ≥ 2 pose blocks [7] (block 0 the reference). GBA's cost is otherwise invariant
// to scaling translations, points and weights together, and the relative factors of
// inconsistent bases prefer the smaller scale (their residuals, in metres, shrink with it), so
// GBA keeps the metric scale the poses came with (from the VIO). One residual per anchored
// keyframe, not one for their sum, so that no reconfiguration keeps the anchor and shrinks.
class ScaleAnchorFactor : public ceres::CostFunction {
 public:
  // distances[k − 1] = d_k.
  ScaleAnchorFactor(std::vector<double> distances, double sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::vector<double> distances_;
  double sigma_;
};

// Point prior r = (X − X₀) / sigma. One block: point_in_world [3].
class PointPriorFactor : public ceres::CostFunction {
 public:
  PointPriorFactor(const Eigen::Vector3d& point0, double sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d point0_;
  double sigma_;
};

}  // namespace bbc
