#pragma once

// Internal to bbc_slam (not installed): how the depth-weight optimizer turns its keyframes and
// map points into factors (docs/design.md, "SLAM side"; the factor list is in the comment of
// slam/optimizer.h). `Factor` is one cost function with its parameter blocks, before it is
// handed to a ceres::Problem (slam/optimizer.cc), to the dense LBA solver
// (slam/dense_lm_solver.h) or linearized for the marginalization (slam/marginalizer.cc).
// The collection templates take any pointer to DepthWeightOptimizer's private State
// (slam/optimizer_state.h); they are instantiated by its members.

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "common/camera.h"
#include "common/pose.h"
#include "runtime/basis_depth.h"
#include "slam/factors.h"
#include "slam/optimizer.h"
#include "slam/point_factors.h"
#include "slam/pose_manifold.h"

namespace bbc::optimizer_internal {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

using Feasibility = std::function<bool(double const* const* parameters)>;

// One factor with its parameter blocks, before it is handed to a Problem or linearized.
struct Factor {
  std::unique_ptr<ceres::CostFunction> cost;
  bool robust = false;
  std::vector<double*> blocks;
  // Empty, or false where a point is behind a camera or a depth is not positive.
  Feasibility feasible;
};

// The marginal prior as a factor on its kept blocks; `block_of(ref)` gives each block's data.
template <class Refs, class BlockOf>
Factor MarginalPriorAsFactor(const MarginalPrior& prior, const Refs& refs, BlockOf&& block_of) {
  Factor f;
  f.cost = std::make_unique<MarginalPriorFactor>(prior);
  for (const auto& ref : refs) f.blocks.push_back(block_of(ref));
  return f;
}

// A factor that fails to evaluate where it is infeasible, so that Ceres rejects a step that
// would switch it off by moving a point behind a camera or a depth below zero (a switched-off
// factor costs nothing, which would make such steps look attractive: scale collapse).
class FeasibilityGuard : public ceres::CostFunction {
 public:
  FeasibilityGuard(std::unique_ptr<ceres::CostFunction> inner, Feasibility feasible)
      : inner_(std::move(inner)), feasible_(std::move(feasible)) {
    set_num_residuals(inner_->num_residuals());
    *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    return feasible_(parameters) && inner_->Evaluate(parameters, residuals, jacobians);
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  Feasibility feasible_;
};

// A camera point of pose block [0] and point block [1] in front of the camera.
bool PointInFront(double const* const* parameters);

// The robust loss on whitened residuals; nullptr for "none".
ceres::LossFunction* MakeLoss(const OptimizerOptions& options);

// The factor options of the relative (`relative`) or the sparse depth factors.
// `lba`: for LBA's relative factors (lba_min_confidence instead of min_confidence).
DepthFactorOptions DepthOptions(bool relative, const OptimizerOptions& options, bool lba = false);

// Whether `sample` of a keyframe has a usable depth (confident, inside, positive), and its
// point in the camera frame.
bool SamplePoint(const Keyframe& kf, const Eigen::Vector2d& sample, double min_confidence,
                 Eigen::Vector3d* point_in_cam);

// The share of i's usable samples (at most `probes`, evenly spread) landing inside j with
// positive depth, at the current estimate.
double Overlap(const Keyframe& i, const Keyframe& j, const OptimizerOptions& options);

// Every residual block's value and ambient Jacobians at `blocks`.
bool EvaluateFactor(const Factor& f, Eigen::VectorXd* r, std::vector<RowMajorMatrix>* J);

// Whether a relative row gets a residual: valid at the current estimate, and not far off
// there (occlusions and depth edges; relative_gate, or with `lba` lba_relative_gate).
bool RowSelected(FixedPoseRelativeDepthFactor::RowStatus status, double residual, const OptimizerOptions& options, bool lba = false);

// The partners j of keyframe i among `solved`: overlapping enough (min_overlap), the
// `max_neighbours` most overlapping ones.
template <class StatePtr>
std::vector<StatePtr> Partners(const StatePtr& i, const std::vector<StatePtr>& solved, const OptimizerOptions& options) {
  std::vector<std::pair<double, StatePtr>> partners;
  for (const StatePtr& j : solved) {
    if (i == j) continue;
    const double overlap = Overlap(i->keyframe, j->keyframe, options);
    if (overlap >= options.min_overlap) partners.emplace_back(overlap, j);
  }
  std::stable_sort(partners.begin(), partners.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  if (options.max_neighbours > 0 && partners.size() > static_cast<size_t>(options.max_neighbours)) {
    partners.resize(options.max_neighbours);
  }
  std::vector<StatePtr> out;
  for (const auto& partner : partners) out.push_back(partner.second);
  return out;
}

// Calls visit(i, j) for each overlapping ordered pair of `solved` keyframes (Partners) that
// has samples in i; with `only`, just the pairs touching that keyframe.
template <class StatePtr, class Visit>
void ForEachRelativePair(const std::vector<StatePtr>& solved, const StatePtr only, const OptimizerOptions& options, Visit&& visit) {
  for (const StatePtr& i : solved) {
    if (i->sample_bases.rows() == 0) continue;
    // With `only` and no neighbour limit, i ≠ only needs its overlap with `only` alone.
    const bool one_partner = only && i != only && options.max_neighbours == 0;
    for (const StatePtr& j : Partners(i, one_partner ? std::vector<StatePtr>{i, only} : solved, options)) {
      if (only && i != only && j != only) continue;
      visit(i, j);
    }
  }
}

// The relative factors among `solved` keyframes: for each overlapping ordered pair (i, j) one
// residual block with the rows of i's usable samples that RowSelected keeps at the current
// estimate. `fixed_poses` (LBA): FixedPoseRelativeDepthFactor on the weights, else
// RelativeDepthPairFactor on poses and weights. With `only`, just the pairs touching that
// keyframe. With `loss` the factors apply it per row themselves (Ceres's loss acts on a
// whole block); without, they give the plain rows and are marked robust (for the dense
// solver, which applies it per row).
template <class StatePtr>
void CollectRelativeFactors(const std::vector<StatePtr>& solved, const StatePtr only, bool fixed_poses, const OptimizerOptions& options,
                            const std::shared_ptr<const ceres::LossFunction>& loss, std::vector<Factor>* out) {
  const DepthFactorOptions relative = DepthOptions(true, options, fixed_poses);
  ForEachRelativePair(solved, only, options, [&](const StatePtr& i, const StatePtr& j) {
    Factor f;
    const double* w_i = i->keyframe.weights.data();
    const double* w_j = j->keyframe.weights.data();
    std::vector<int> rows;
    double r = 0.0;
    if (fixed_poses) {
      const Pose T_j_i = PoseFromBlock(j->pose) * PoseFromBlock(i->pose).Inverse();
      const FixedPoseRelativeDepthFactor all(i->sample_bases, i->sample_rays, T_j_i, j->keyframe.basis_depth, j->interleaved,
                                             i->keyframe.camera, relative, loss);
      for (int k = 0; k < all.num_residuals(); ++k) {
        const auto status = all.EvaluateRow(k, w_i, w_j, &r, nullptr, nullptr);
        if (RowSelected(status, r, options, /*lba=*/true)) rows.push_back(k);
      }
      if (rows.empty()) return;
      f.cost = all.Select(rows);
      f.blocks = {i->keyframe.weights.data(), j->keyframe.weights.data()};
    } else {
      const RelativeDepthPairFactor all(i->sample_bases, i->sample_rays, j->keyframe.basis_depth, j->interleaved, i->keyframe.camera,
                                        relative, loss);
      const double* params[4] = {i->pose, j->pose, w_i, w_j};
      for (int k = 0; k < all.num_residuals(); ++k) {
        if (!i->sample_strict[k]) continue;  // confident rows only where poses move
        const auto status = all.EvaluateRow(k, params, &r, nullptr);
        if (RowSelected(status, r, options)) rows.push_back(k);
      }
      if (rows.empty()) return;
      f.cost = all.Select(rows);
      f.blocks = {i->pose, j->pose, i->keyframe.weights.data(), j->keyframe.weights.data()};
    }
    f.robust = !loss;
    out->push_back(std::move(f));
  });
}

// The prior r = √info (ŵ − w) (the paper's Eq. (12)) on each solved keyframe's weight block,
// ŵ its value now.
template <class StatePtr>
void CollectWeightPriors(const std::vector<StatePtr>& solved, const OptimizerOptions& options, std::vector<Factor>* out) {
  const double sqrt_info = std::sqrt(options.prior_information);
  for (const StatePtr& s : solved) {
    Factor f;
    f.cost = std::make_unique<PriorWeightFactor>(s->keyframe.weights, sqrt_info);
    f.blocks = {s->keyframe.weights.data()};
    out->push_back(std::move(f));
  }
}

// LBA's sparse depth factors, poses and points constant: one FixedPointsDepthWeightFactor per
// solved keyframe with a row per observation that SparseDepthWeightFactor would use (in
// front, inside, confident). `loss` as for CollectRelativeFactors.
template <class StatePtr>
void CollectFixedPointFactors(const std::vector<StatePtr>& solved, const std::vector<MapPoint>& points, const OptimizerOptions& options,
                              const std::shared_ptr<const ceres::LossFunction>& loss, std::vector<Factor>* out) {
  std::map<int64_t, StatePtr> by_id;
  for (const StatePtr& s : solved) by_id[s->keyframe.id] = s;
  std::map<StatePtr, std::pair<std::vector<double>, std::vector<Eigen::VectorXd>>> rows;
  Eigen::VectorXd values;
  for (const MapPoint& point : points) {
    for (const auto& observation : point.observations) {
      const auto it = by_id.find(observation.first);
      if (it == by_id.end()) continue;
      const StatePtr s = it->second;
      const BasisDepth& bd = *s->keyframe.basis_depth;
      const PinholeCamera& camera = s->keyframe.camera;
      const Eigen::Vector3d X = TransformToCamera(s->pose, point.position);
      if (!X.allFinite() || !(X.z() >= kMinPointDepth)) continue;
      const double u = camera.fx() * X.x() / X.z() + camera.cx(), v = camera.fy() * X.y() / X.z() + camera.cy();
      values.resize(bd.num_bases());
      if (!bd.Sample(u, v, values.data()) || !values.allFinite()) continue;
      if (options.min_confidence > 0 && !(bd.SampleConfidence(u, v) >= options.min_confidence)) continue;
      rows[s].first.push_back(X.z());
      rows[s].second.push_back(values);
    }
  }
  for (const StatePtr& s : solved) {
    const auto it = rows.find(s);
    if (it == rows.end()) continue;
    const auto& [depths, bases] = it->second;
    Eigen::VectorXd z(static_cast<Eigen::Index>(depths.size()));
    RowMajorMatrix B(static_cast<Eigen::Index>(depths.size()), s->keyframe.basis_depth->num_bases());
    for (size_t k = 0; k < depths.size(); ++k) {
      z[static_cast<Eigen::Index>(k)] = depths[k];
      B.row(static_cast<Eigen::Index>(k)) = bases[k].transpose();
    }
    Factor f;
    f.cost = std::make_unique<FixedPointsDepthWeightFactor>(std::move(z), std::move(B), options.sparse_sigma, loss);
    f.robust = !loss;
    f.blocks = {s->keyframe.weights.data()};
    out->push_back(std::move(f));
  }
}

// The sparse depth factors of the map points' observations in `solved` keyframes and, when
// asked, their reprojection factors (and sensor depth factors where a view has a sensor
// depth); with `only`, just those of that keyframe.
template <class StatePtr>
void CollectPointFactors(const std::vector<StatePtr>& solved, const StatePtr only, std::vector<MapPoint>& points, bool reprojection,
                         const OptimizerOptions& options, std::vector<Factor>* out) {
  const DepthFactorOptions sparse = DepthOptions(false, options);
  std::map<int64_t, StatePtr> by_id;
  for (const StatePtr& s : solved) {
    if (!only || s == only) by_id[s->keyframe.id] = s;
  }
  for (MapPoint& point : points) {
    for (size_t o = 0; o < point.observations.size(); ++o) {
      const auto& [id, pixel] = point.observations[o];
      const auto it = by_id.find(id);
      if (it == by_id.end()) continue;
      StatePtr s = it->second;
      Factor f;
      f.cost = std::make_unique<SparseDepthWeightFactor>(s->keyframe.basis_depth, s->keyframe.camera, sparse);
      f.blocks = std::vector<double*>{s->pose, point.position.data(), s->keyframe.weights.data()};
      std::vector<const double*> params(f.blocks.begin(), f.blocks.end());
      if (static_cast<const SparseDepthWeightFactor&>(*f.cost).Valid(params.data())) {
        f.robust = true;
        f.feasible = PointInFront;
        out->push_back(std::move(f));
      }
      if (reprojection && PointInFront(params.data())) {
        Factor g;
        g.cost = std::make_unique<ReprojectionFactor>(s->keyframe.camera, pixel, options.reprojection_sigma_px);
        g.blocks = std::vector<double*>{s->pose, point.position.data()};
        g.feasible = PointInFront;
        // Robust like the depth factors: a track that slid off its corner by a pixel is 7σ at
        // σ = 0.15 px, and the quadratic pulled GBA's poses (docs/design.md "SLAM integration").
        g.robust = true;
        out->push_back(std::move(g));
        // With the sensor's depth at this view: an RGB-D observation (SensorDepthFactor).
        const double depth = o < point.depths.size() ? point.depths[o] : 0.0;
        if (depth > 0 && options.sensor_depth_sigma > 0) {
          Factor h;
          h.cost = std::make_unique<SensorDepthFactor>(depth, options.sensor_depth_sigma);
          h.blocks = std::vector<double*>{s->pose, point.position.data()};
          h.robust = true;
          h.feasible = PointInFront;
          out->push_back(std::move(h));
        }
      }
    }
  }
}

}  // namespace bbc::optimizer_internal
