// The marginalization of the keyframe leaving the window (DepthWeightOptimizer::
// MarginalizeOldest; docs/design.md, "SLAM side"): every factor touching the leaving
// keyframe's pose and weights, the previous marginal prior and the priors of the map points
// that leave with it, linearized at the current estimate into the dense tangent-space system
// H = Σ JᵀJ, b = Σ Jᵀr, whose Schur complement (Marginalize() in slam/marginalization.h) onto the
// remaining window blocks and the shared map points is the new marginal prior.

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
#include "slam/factors.h"
#include "slam/optimizer.h"
#include "slam/optimizer_state.h"
#include "slam/point_factors.h"
#include "slam/pose_manifold.h"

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

void DepthWeightOptimizer::MarginalizeOldest() {
  State* leaving = keyframes_[window_begin_].get();
  std::vector<State*> window;
  for (size_t k = window_begin_; k < keyframes_.size(); ++k) window.push_back(keyframes_[k].get());

  // The factors touching the leaving keyframe and the old prior (the relative rows are
  // linearized straight into H below).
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
  // Candidates to keep: (remaining views, index), most viewed first; past max_prior_points,
  // points of the old prior are marginalized and new ones held constant.
  std::vector<std::pair<int, int>> keep_candidates;
  std::vector<int> marginalized_points, kept_points;
  for (int k = 0; k < static_cast<int>(points_.size()); ++k) {
    int seen_by_leaving = 0, seen_by_remaining = 0;
    for (const auto& observation : points_[k].observations) {
      seen_by_leaving += observation.first == leaving->keyframe.id;
      seen_by_remaining += static_cast<int>(remaining.count(observation.first));
    }
    const bool in_prior = prior_points.count(k) > 0;
    if (!in_prior && !(seen_by_leaving > 0 && seen_by_leaving + seen_by_remaining >= 2)) continue;
    if (seen_by_remaining == 0) {
      marginalized_points.push_back(k);
    } else {
      keep_candidates.emplace_back(seen_by_remaining, k);
    }
  }
  std::stable_sort(keep_candidates.begin(), keep_candidates.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (size_t c = 0; c < keep_candidates.size(); ++c) {
    const int k = keep_candidates[c].second;
    if (static_cast<int>(c) < options_.max_prior_points) {
      kept_points.push_back(k);
    } else if (prior_points.count(k)) {
      marginalized_points.push_back(k);
    }
  }
  std::sort(kept_points.begin(), kept_points.end());

  // Tangent-space layout: the marginalized blocks first (the leaving keyframe's, its points),
  // then the kept ones.
  struct Slot {
    int offset, tangent;
    bool pose;
  };
  std::map<const double*, Slot> layout;
  int dim = 0;
  const auto add_block = [&](double* block, int tangent, bool pose) {
    if (layout.count(block)) return false;
    layout[block] = {dim, tangent, pose};
    dim += tangent;
    return true;
  };
  const auto add = [&](State* s, bool pose) {
    if (pose && PoseFixed(*s)) return false;
    return add_block(pose ? s->pose : s->keyframe.weights.data(), pose ? kPoseTangentSize : static_cast<int>(s->keyframe.weights.size()), pose);
  };
  add(leaving, false);
  add(leaving, true);
  for (int k : marginalized_points) {
    add_block(points_[k].position.data(), 3, false);
    // Its prior leaves the problem with it (once: a point is marginalized once).
    if (options_.point_prior_sigma > 0 && marginalized_points_.insert(k).second) {
      Factor f;
      f.cost = std::make_unique<PointPriorFactor>(point_priors_[k], options_.point_prior_sigma);
      f.blocks = {points_[k].position.data()};
      factors.push_back(std::move(f));
    }
  }
  const int marginalized_size = dim;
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
  for (int k : kept_points) {
    if (!add_block(points_[k].position.data(), 3, false)) continue;
    PriorBlockRef ref;
    ref.point = k;
    kept_refs.push_back(ref);
    PriorBlock block;
    block.x0 = points_[k].position;
    kept.push_back(block);
  }

  // H = Σ JᵀJ, b = Σ Jᵀr with robust residuals reweighted by √ρ'(|r|²).
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(dim);
  std::unique_ptr<ceres::LossFunction> loss(MakeLoss(options_));
  const PoseManifold manifold;
  std::map<const double*, Eigen::Matrix<double, kPoseSize, kPoseTangentSize, Eigen::RowMajor>> plus_jacobians;
  for (const auto& [block, slot] : layout) {
    if (slot.pose) manifold.PlusJacobian(block, plus_jacobians[block].data());
  }
  Eigen::VectorXd r, rs, bc;
  std::vector<RowMajorMatrix> J;
  // Per factor: its tangent Jacobian columns side by side (Jc), and where they go in H.
  RowMajorMatrix Jc;
  Eigen::MatrixXd Hc;
  struct Span {
    int offset, column, size;
  };
  std::vector<Span> spans;
  // The spans of the blocks that are in the layout; returns the number of columns.
  const auto make_spans = [&](const std::vector<double*>& blocks) {
    spans.clear();
    int columns = 0;
    for (double* block : blocks) {
      const auto it = layout.find(block);
      if (it == layout.end()) continue;
      spans.push_back({it->second.offset, columns, it->second.tangent});
      columns += it->second.tangent;
    }
    return columns;
  };
  // H += JcᵀJc, b += Jcᵀ rs over the first `rows` rows.
  const auto accumulate = [&](int rows) {
    const auto Jr = Jc.topRows(rows);
    Hc.setZero(Jc.cols(), Jc.cols());
    Hc.selfadjointView<Eigen::Lower>().rankUpdate(Jr.transpose());
    Hc.triangularView<Eigen::StrictlyUpper>() = Hc.transpose();
    bc.noalias() = Jr.transpose() * rs.head(rows);
    for (const Span& a : spans) {
      b.segment(a.offset, a.size) += bc.segment(a.column, a.size);
      for (const Span& c : spans) H.block(a.offset, c.offset, a.size, c.size) += Hc.block(a.column, c.column, a.size, c.size);
    }
  };

  // The relative rows of the pairs with the leaving keyframe, each evaluated once with its
  // Jacobians: the rows RowSelected keeps, the loss per row (ApplyRobustLossPerRow), as the
  // pair factors of GBA apply it.
  const DepthFactorOptions relative = DepthOptions(true, options_);
  ForEachRelativePair(window, leaving, options_, [&](State* i, State* j) {
    const RelativeDepthPairFactor all(i->sample_bases, i->sample_rays, j->keyframe.basis_depth, j->interleaved, i->keyframe.camera,
                                      relative);
    const std::vector<double*> blocks = {i->pose, j->pose, i->keyframe.weights.data(), j->keyframe.weights.data()};
    const double* params[4] = {blocks[0], blocks[1], blocks[2], blocks[3]};
    const std::vector<int32_t>& sizes = all.parameter_block_sizes();
    const int columns = make_spans(blocks);
    if (columns == 0) return;
    Jc.resize(all.num_residuals(), columns);
    rs.resize(all.num_residuals());
    double row_buffer[4][std::max(kPoseSize, kMaxFactorBases)];
    double* row_jacobians[4] = {row_buffer[0], row_buffer[1], row_buffer[2], row_buffer[3]};
    int rows = 0;
    for (int k = 0; k < all.num_residuals(); ++k) {
      double residual = 0.0;
      const auto status = all.EvaluateRow(k, params, &residual, row_jacobians);  // before reading `residual`
      if (!RowSelected(status, residual, options_)) continue;
      if (loss) ApplyRobustLossPerRow(*loss, 1, sizes, &residual, row_jacobians);
      for (size_t blk = 0, s = 0; blk < blocks.size(); ++blk) {
        const auto it = layout.find(blocks[blk]);
        if (it == layout.end()) continue;
        if (it->second.pose) {
          Jc.row(rows).segment(spans[s].column, spans[s].size).noalias() =
              Eigen::Map<const Eigen::Matrix<double, 1, kPoseSize>>(row_jacobians[blk]) * plus_jacobians[blocks[blk]];
        } else {
          Jc.row(rows).segment(spans[s].column, spans[s].size) = Eigen::Map<const Eigen::RowVectorXd>(row_jacobians[blk], sizes[blk]);
        }
        ++s;
      }
      rs[rows++] = residual;
    }
    if (rows > 0) accumulate(rows);
  });

  for (const Factor& f : factors) {
    if (!EvaluateFactor(f, &r, &J)) continue;
    double scale = 1.0;
    if (f.robust && loss) {
      double rho[3];
      loss->Evaluate(r.squaredNorm(), rho);
      scale = std::sqrt(std::max(rho[1], 0.0));
    }
    const int columns = make_spans(f.blocks);
    if (columns == 0) continue;
    Jc.resize(r.size(), columns);
    for (size_t k = 0, s = 0; k < f.blocks.size(); ++k) {
      const auto it = layout.find(f.blocks[k]);
      if (it == layout.end()) continue;
      if (it->second.pose) {
        Jc.middleCols(spans[s].column, spans[s].size).noalias() = scale * (J[k] * plus_jacobians[f.blocks[k]]);
      } else {
        Jc.middleCols(spans[s].column, spans[s].size) = scale * J[k];
      }
      ++s;
    }
    rs = scale * r;
    accumulate(static_cast<int>(r.size()));
  }
  ++num_marginalized_;
  if (kept.empty()) {
    prior_.reset();
    prior_refs_.clear();
    return;
  }
  MarginalPrior prior = Marginalize(H, b, marginalized_size, kept);
  if (prior.J0.rows() == 0 || !prior.J0.allFinite() || !prior.r0.allFinite()) {
    prior_.reset();
    prior_refs_.clear();
    return;
  }
  prior_ = std::move(prior);
  prior_refs_ = std::move(kept_refs);
}

}  // namespace bbc
