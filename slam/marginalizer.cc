// The marginalization of the keyframe leaving the window (DepthWeightOptimizer::
// MarginalizeOldest; docs/design.md, "SLAM side"): every factor touching the leaving
// keyframe's pose and weights, the previous marginal prior and the priors of the map points
// that leave with it, linearized at the current estimate into the dense tangent-space system
// H = Σ JᵀJ, b = Σ Jᵀr (TangentSystem), whose Schur complement (Marginalize(); both in
// slam/marginalization.h) onto the remaining window blocks and the shared map points is the
// new marginal prior.

#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <utility>
#include <vector>

#include "slam/factor_collection.h"
#include "slam/marginalization.h"
#include "slam/optimizer.h"
#include "slam/optimizer_state.h"
#include "slam/point_factors.h"
#include "slam/pose_manifold.h"
#include "slam/relative_depth_factors.h"
#include "slam/robust_rows.h"

namespace bbc {

using optimizer_internal::CollectPointFactors;
using optimizer_internal::CollectWeightPriors;
using optimizer_internal::DepthOptions;
using optimizer_internal::EvaluateFactor;
using optimizer_internal::Factor;
using optimizer_internal::ForEachRelativePair;
using optimizer_internal::MakeLoss;
using optimizer_internal::MarginalPriorAsFactor;
using optimizer_internal::RowMajorMatrix;
using optimizer_internal::RowSelected;

namespace {

// The map points of a marginalization (see MarginalizeOldest): those marginalized with the
// leaving keyframe and those kept in the new prior, both in increasing index order.
struct PointChoice {
  std::vector<int> marginalized, kept;
};

PointChoice ChoosePoints(const std::vector<MapPoint>& points, int64_t leaving, const std::set<int64_t>& remaining,
                         const std::set<int>& prior_points, int max_prior_points) {
  // Candidates to keep: (remaining views, index), most viewed first; past max_prior_points,
  // points of the old prior are marginalized and new ones held constant.
  std::vector<std::pair<int, int>> keep_candidates;
  PointChoice choice;
  for (int k = 0; k < static_cast<int>(points.size()); ++k) {
    int seen_by_leaving = 0, seen_by_remaining = 0;
    for (const auto& observation : points[k].observations) {
      seen_by_leaving += observation.first == leaving;
      seen_by_remaining += static_cast<int>(remaining.count(observation.first));
    }
    const bool in_prior = prior_points.count(k) > 0;
    if (!in_prior && !(seen_by_leaving > 0 && seen_by_leaving + seen_by_remaining >= 2)) continue;
    if (seen_by_remaining == 0) {
      choice.marginalized.push_back(k);
    } else {
      keep_candidates.emplace_back(seen_by_remaining, k);
    }
  }
  std::stable_sort(keep_candidates.begin(), keep_candidates.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (size_t c = 0; c < keep_candidates.size(); ++c) {
    const int k = keep_candidates[c].second;
    if (static_cast<int>(c) < max_prior_points) {
      choice.kept.push_back(k);
    } else if (prior_points.count(k)) {
      choice.marginalized.push_back(k);
    }
  }
  std::sort(choice.kept.begin(), choice.kept.end());
  return choice;
}

}  // namespace

void DepthWeightOptimizer::MarginalizeOldest() {
  State* leaving = keyframes_[window_begin_].get();
  std::vector<State*> window;
  for (size_t k = window_begin_; k < keyframes_.size(); ++k) window.push_back(keyframes_[k].get());

  // The factors touching the leaving keyframe and the old prior (the relative rows are
  // linearized straight into the system below).
  std::vector<Factor> factors;
  CollectPointFactors<State*>(window, leaving, points_, /*reprojection=*/true, options_, &factors);
  CollectWeightPriors<State*>({leaving}, options_, &factors);
  if (prior_) factors.push_back(MarginalPriorAsFactor(*prior_, prior_refs_, [&](const PriorBlockRef& ref) { return PriorBlockData(ref); }));

  // The map points that are variables here, as they are in GBA: those of the old prior, and
  // those the leaving keyframe observes that have at least two views among the window's
  // keyframes (GBA holds points with fewer constant). Of these, points that no remaining
  // window keyframe observes are marginalized with the keyframe; the others are kept.
  std::set<int> prior_points;
  for (const PriorBlockRef& ref : prior_refs_) {
    if (ref.point >= 0) prior_points.insert(ref.point);
  }
  std::set<int64_t> remaining;
  for (State* s : window) {
    if (s != leaving) remaining.insert(s->keyframe.id);
  }
  const PointChoice points = ChoosePoints(points_, leaving->keyframe.id, remaining, prior_points, options_.max_prior_points);

  // Tangent-space layout: the marginalized blocks first (the leaving keyframe's, its points),
  // then the kept ones.
  TangentSystem system;
  const auto add = [&](State* s, bool pose) {
    if (pose && PoseFixed(*s)) return false;
    return system.AddBlock(pose ? s->pose : s->keyframe.weights.data(),
                           pose ? kPoseTangentSize : static_cast<int>(s->keyframe.weights.size()), pose);
  };
  add(leaving, false);
  add(leaving, true);
  for (int k : points.marginalized) {
    system.AddBlock(points_[k].position.data(), 3, false);
    // Its prior leaves the problem with it (once: a point is marginalized once).
    if (options_.point_prior_sigma > 0 && marginalized_points_.insert(k).second) {
      Factor f;
      f.cost = std::make_unique<PointPriorFactor>(point_priors_[k], options_.point_prior_sigma);
      f.blocks = {points_[k].position.data()};
      factors.push_back(std::move(f));
    }
  }
  const int marginalized_size = system.size();
  std::vector<PriorBlockRef> kept_refs;
  std::vector<PriorBlock> kept;
  for (State* s : window) {
    if (s == leaving) continue;
    for (bool pose : {true, false}) {
      if (!add(s, pose)) continue;
      PriorBlockRef ref;
      ref.keyframe_id = s->keyframe.id;
      ref.pose = pose;
      kept_refs.push_back(ref);
      PriorBlock block;
      block.kind = pose ? PriorBlock::Kind::kPose : PriorBlock::Kind::kEuclidean;
      block.x0 = pose ? Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(s->pose, kPoseSize)) : s->keyframe.weights;
      kept.push_back(block);
    }
  }
  for (int k : points.kept) {
    if (!system.AddBlock(points_[k].position.data(), 3, false)) continue;
    PriorBlockRef ref;
    ref.point = k;
    kept_refs.push_back(ref);
    PriorBlock block;
    block.x0 = points_[k].position;
    kept.push_back(block);
  }

  // The relative rows of the pairs with the leaving keyframe, each evaluated once with its
  // Jacobians: the rows RowSelected keeps, each a robust term of its own (RobustWeight, the
  // rule of slam/robust_rows.h, as the dense LBA solver weights them).
  std::unique_ptr<ceres::LossFunction> loss(MakeLoss(options_));
  const DepthFactorOptions relative = DepthOptions(true, options_);
  ForEachRelativePair(window, leaving, options_, [&](State* i, State* j) {
    const RelativeDepthPairFactor all(i->sample_bases, i->sample_rays, j->keyframe.basis_depth, j->interleaved, i->keyframe.camera,
                                      relative);
    const std::vector<double*> blocks = {i->pose, j->pose, i->keyframe.weights.data(), j->keyframe.weights.data()};
    if (!system.BeginRows(blocks, all.num_residuals())) return;
    const double* params[4] = {blocks[0], blocks[1], blocks[2], blocks[3]};
    const std::vector<int32_t>& sizes = all.parameter_block_sizes();
    double row_buffer[4][std::max(kPoseSize, kMaxFactorBases)];
    double* row_jacobians[4] = {row_buffer[0], row_buffer[1], row_buffer[2], row_buffer[3]};
    for (int k = 0; k < all.num_residuals(); ++k) {
      if (!i->sample_strict[k]) continue;  // confident rows only where poses move (as GBA's)
      double residual = 0.0;
      const auto status = all.EvaluateRow(k, params, &residual, row_jacobians);  // before reading `residual`
      if (!RowSelected(status, residual, options_)) continue;
      const double scale = loss ? std::sqrt(RobustWeight(*loss, residual * residual)) : 1.0;
      system.AddRow(residual, row_jacobians, sizes, scale);
    }
    system.EndRows();
  });

  // The other factors, a robust one a term as a whole residual block (the same rule).
  Eigen::VectorXd r;
  std::vector<RowMajorMatrix> J;
  for (const Factor& f : factors) {
    if (!EvaluateFactor(f, &r, &J)) continue;
    const double scale = f.robust && loss ? std::sqrt(RobustWeight(*loss, r.squaredNorm())) : 1.0;
    system.AddTerm(f.blocks, r, J, scale);
  }
  ++num_marginalized_;
  if (kept.empty()) {
    prior_.reset();
    prior_refs_.clear();
    return;
  }
  MarginalPrior prior = Marginalize(system.H(), system.b(), marginalized_size, kept);
  if (prior.J0.rows() == 0 || !prior.J0.allFinite() || !prior.r0.allFinite()) {
    prior_.reset();
    prior_refs_.clear();
    return;
  }
  prior_ = std::move(prior);
  prior_refs_ = std::move(kept_refs);
}

}  // namespace bbc
