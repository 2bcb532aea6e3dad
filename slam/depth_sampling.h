#pragma once

// Internal to bbc_slam (not installed): what the sparse and the relative depth factors share
// (slam/sparse_depth_factors.cc, slam/relative_depth_factors.cc): projecting a camera point
// into a prediction and sampling its bases there, the residual's derivative by the camera
// point, the switched-off residual, and the constructors' checks.

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <algorithm>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/check.h"
#include "runtime/basis_depth.h"
#include "slam/depth_factor_options.h"

namespace bbc::factor_internal {

// N basis values without a heap allocation per evaluation.
using BasisVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxFactorBases, 1>;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The bases and their image gradients where a camera point projects, and d(u, v)/d(point).
struct DepthSample {
  BasisVector bases, d_bases_du, d_bases_dv;
  Eigen::Matrix<double, 2, 3> d_uv_d_cam;
};

// Projects `point_in_cam` into `basis_depth`; false when it is not finite, closer than
// min_depth, outside the image or on a pixel below min_confidence.
inline bool ProjectAndSample(const BasisDepth& basis_depth, const PinholeCamera& camera, const DepthFactorOptions& options,
                             const Eigen::Vector3d& point_in_cam, DepthSample* s) {
  if (!point_in_cam.allFinite() || !(point_in_cam.z() >= options.min_depth)) return false;
  const double inv_z = 1.0 / point_in_cam.z();
  const double u = camera.fx() * point_in_cam.x() * inv_z + camera.cx();
  const double v = camera.fy() * point_in_cam.y() * inv_z + camera.cy();
  const int n = basis_depth.num_bases();
  s->bases.resize(n);
  s->d_bases_du.resize(n);
  s->d_bases_dv.resize(n);
  if (!basis_depth.SampleWithGradient(u, v, s->bases.data(), s->d_bases_du.data(), s->d_bases_dv.data())) return false;
  if (options.min_confidence > 0 && !(basis_depth.SampleConfidence(u, v) >= options.min_confidence)) return false;
  s->d_uv_d_cam = camera.ProjectionJacobian(point_in_cam);
  return s->bases.allFinite() && s->d_bases_du.allFinite() && s->d_bases_dv.allFinite();
}

// d r / d point_in_cam for r = (z − B(π(X))ᵀ w) / sigma.
template <class Weights>
inline Eigen::RowVector3d ResidualByCameraPoint(const DepthSample& s, const Weights& weights, double sigma) {
  const Eigen::RowVector2d d_depth_d_uv(s.d_bases_du.dot(weights), s.d_bases_dv.dot(weights));
  return (Eigen::RowVector3d(0, 0, 1) - d_depth_d_uv * s.d_uv_d_cam) / sigma;
}

// Residuals 0 and every requested Jacobian 0.
inline void SetSwitchedOff(const ceres::CostFunction& f, double* residuals, double** jacobians) {
  std::fill(residuals, residuals + f.num_residuals(), 0.0);
  if (!jacobians) return;
  const std::vector<int32_t>& sizes = f.parameter_block_sizes();
  for (size_t k = 0; k < sizes.size(); ++k) {
    if (jacobians[k]) std::fill(jacobians[k], jacobians[k] + f.num_residuals() * sizes[k], 0.0);
  }
}

// The constructors' checks: a BasisDepth of 1 … kMaxFactorBases bases of the camera's size,
// valid options.
inline void CheckBasisDepth(const BasisDepth* basis_depth, const PinholeCamera& camera, const char* what) {
  BBC_CHECK(basis_depth != nullptr) << what << ": no BasisDepth";
  BBC_CHECK(basis_depth->num_bases() > 0 && basis_depth->num_bases() <= kMaxFactorBases)
      << what << ": " << basis_depth->num_bases() << " bases, must be 1 … " << kMaxFactorBases;
  BBC_CHECK(camera.width() == basis_depth->size().width && camera.height() == basis_depth->size().height)
      << what << ": camera " << camera.width() << "×" << camera.height() << " but bases "
      << basis_depth->size().width << "×" << basis_depth->size().height;
}

inline void CheckOptions(const DepthFactorOptions& options, const char* what) {
  const std::string message = options.Validate();
  BBC_CHECK(message.empty()) << what << ": " << message;
}

}  // namespace bbc::factor_internal
