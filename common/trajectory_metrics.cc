#include "common/trajectory_metrics.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "common/check.h"

namespace bbc {

Similarity Umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                   bool with_scale) {
  if (src.size() != dst.size()) {
    BBC_THROW() << "trajectory alignment: " << src.size() << " estimated and " << dst.size()
                << " ground-truth positions (they must correspond one to one)";
  }
  if (src.size() < 3) {
    BBC_THROW() << "trajectory alignment: " << src.size() << " positions, at least 3 needed";
  }
  const double n = static_cast<double>(src.size());
  Eigen::Vector3d mean_src = Eigen::Vector3d::Zero(), mean_dst = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    BBC_CHECK(src[i].allFinite() && dst[i].allFinite()) << "trajectory alignment: position " << i << " not finite";
    mean_src += src[i];
    mean_dst += dst[i];
  }
  mean_src /= n;
  mean_dst /= n;
  // Umeyama (1991), eqs. (36)–(42): Σ = 1/n Σ (y − μ_y)(x − μ_x)ᵀ = U D Vᵀ, R = U S Vᵀ,
  // c = tr(D S) / σ_x², t = μ_y − c R μ_x.
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var_src = 0.0;
  for (size_t i = 0; i < src.size(); ++i) {
    const Eigen::Vector3d x = src[i] - mean_src;
    cov += (dst[i] - mean_dst) * x.transpose();
    var_src += x.squaredNorm();
  }
  cov /= n;
  var_src /= n;
  if (!(var_src > 1e-18)) {
    BBC_THROW() << "trajectory alignment: the estimated positions all coincide (no motion to align)";
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  // S flips the weakest direction when U Vᵀ would be a reflection (eq. 43 with the rank
  // deficient case folded in: det(U) det(V) is what decides).
  Eigen::Vector3d s(1.0, 1.0, 1.0);
  if (U.determinant() * V.determinant() < 0.0) s(2) = -1.0;
  Similarity out;
  out.R = U * s.asDiagonal() * V.transpose();
  out.scale = with_scale ? svd.singularValues().dot(s) / var_src : 1.0;
  out.t = mean_dst - out.scale * (out.R * mean_src);
  return out;
}

namespace {

Eigen::Vector3d Centre(const Pose& T_cam_world) {
  return -(T_cam_world.R().transpose() * T_cam_world.translation());
}

}  // namespace

ApeResult ComputeApe(const std::vector<Pose>& estimate, const std::vector<Pose>& ground_truth, bool with_scale) {
  std::vector<Eigen::Vector3d> c_est, c_gt;
  c_est.reserve(estimate.size());
  c_gt.reserve(ground_truth.size());
  for (const Pose& p : estimate) c_est.push_back(Centre(p));
  for (const Pose& p : ground_truth) c_gt.push_back(Centre(p));
  ApeResult out;
  out.alignment = Umeyama(c_est, c_gt, with_scale);
  out.poses = static_cast<int>(c_est.size());
  double sum_sq = 0.0, sum = 0.0;
  for (size_t i = 0; i < c_est.size(); ++i) {
    const double e = (c_gt[i] - out.alignment * c_est[i]).norm();
    sum_sq += e * e;
    sum += e;
    out.max = std::max(out.max, e);
    if (i > 0) out.path_length += (c_gt[i] - c_gt[i - 1]).norm();
  }
  out.rmse = std::sqrt(sum_sq / out.poses);
  out.mean = sum / out.poses;
  return out;
}

Pose AlignPose(const Similarity& alignment, const Pose& T_cam_world) {
  // World' = S world: the camera keeps its orientation relative to the moved world,
  // R_cam_world' = R_cam_world R_Sᵀ, and its centre moves to S c.
  const Eigen::Matrix3d R_cam_world = T_cam_world.R() * alignment.R.transpose();
  const Eigen::Vector3d centre = alignment * Centre(T_cam_world);
  return Pose(Eigen::Quaterniond(R_cam_world), -(R_cam_world * centre));
}

}  // namespace bbc
