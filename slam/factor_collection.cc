// The non-template factor collection helpers of slam/factor_collection.h (docs/design.md,
// "SLAM side").

#include "slam/factor_collection.h"

#include <algorithm>
#include <cmath>

namespace bbc::optimizer_internal {

bool PointInFront(double const* const* parameters) {
  return TransformToCamera(parameters[0], Eigen::Map<const Eigen::Vector3d>(parameters[1])).z() >= kMinPointDepth;
}

ceres::LossFunction* MakeLoss(const OptimizerOptions& options) {
  if (options.robust_loss == "huber") return new ceres::HuberLoss(options.huber_delta);
  if (options.robust_loss == "cauchy") return new ceres::CauchyLoss(options.huber_delta);
  return nullptr;
}

DepthFactorOptions DepthOptions(bool relative, const OptimizerOptions& options, bool lba) {
  DepthFactorOptions d;
  d.sigma = relative ? options.relative_sigma : options.sparse_sigma;
  d.max_cell_depth_ratio = relative ? options.max_cell_depth_ratio : 0.0;
  d.min_confidence = relative && lba ? options.LbaMinConfidence() : options.min_confidence;
  d.min_depth = kMinPointDepth;
  return d;
}

bool SamplePoint(const Keyframe& kf, const Eigen::Vector2d& sample, double min_confidence, Eigen::Vector3d* point_in_cam) {
  const BasisDepth& bd = *kf.basis_depth;
  if (min_confidence > 0 && !(bd.SampleConfidence(sample.x(), sample.y()) >= min_confidence)) return false;
  double values[kMaxFactorBases];
  if (!bd.Sample(sample.x(), sample.y(), values)) return false;
  const double depth = Eigen::Map<const Eigen::VectorXd>(values, bd.num_bases()).dot(kf.weights);
  if (!std::isfinite(depth) || depth < kMinPointDepth) return false;
  *point_in_cam = kf.camera.Unproject(sample, depth);
  return true;
}

double Overlap(const Keyframe& i, const Keyframe& j, const OptimizerOptions& options) {
  const size_t n = i.samples.size();
  if (n == 0) return 0.0;
  const size_t step = std::max<size_t>(1, n / static_cast<size_t>(options.overlap_probes));
  const Pose T_j_i = j.T_cam_world * i.T_cam_world.Inverse();
  int usable = 0, landed = 0;
  for (size_t k = 0; k < n; k += step) {
    Eigen::Vector3d point_in_i;
    if (!SamplePoint(i, i.samples[k], options.min_confidence, &point_in_i)) continue;
    ++usable;
    const Eigen::Vector3d point_in_j = T_j_i * point_in_i;
    if (point_in_j.z() >= kMinPointDepth && j.camera.Contains(j.camera.Project(point_in_j))) ++landed;
  }
  return usable > 0 ? static_cast<double>(landed) / usable : 0.0;
}

bool EvaluateFactor(const Factor& f, Eigen::VectorXd* r, std::vector<RowMajorMatrix>* J) {
  const ceres::CostFunction& c = *f.cost;
  r->resize(c.num_residuals());
  J->resize(f.blocks.size());
  std::vector<double*> J_ptrs;
  for (size_t k = 0; k < f.blocks.size(); ++k) (*J)[k].resize(c.num_residuals(), c.parameter_block_sizes()[k]);
  for (RowMajorMatrix& m : *J) J_ptrs.push_back(m.data());
  std::vector<const double*> params(f.blocks.begin(), f.blocks.end());
  return c.Evaluate(params.data(), r->data(), J_ptrs.data()) && r->allFinite();
}

bool RowSelected(FixedPoseRelativeDepthFactor::RowStatus status, double residual, const OptimizerOptions& options, bool lba) {
  if (status != FixedPoseRelativeDepthFactor::RowStatus::kValid) return false;
  const double gate = lba ? options.LbaRelativeGate() : options.relative_gate;
  return !(gate > 0 && std::abs(residual) * options.relative_sigma > gate);
}

}  // namespace bbc::optimizer_internal
