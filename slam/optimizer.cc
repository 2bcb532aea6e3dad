// The depth-weight optimizer's options and core (slam/optimizer.h; docs/design.md, "SLAM
// side"): keyframes and map points in, the single-frame weight fit, and Solve(), which builds
// LBA's and GBA's factors (slam/factor_collection.h) and hands them to the dense LBA solver
// (slam/dense_lm_solver.h) or to Ceres. The marginalization of a keyframe leaving the window
// is in slam/marginalizer.cc, the point factors in slam/point_factors.cc.

#include "slam/optimizer.h"

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.h"
#include "common/timer.h"
#include "slam/body_pose.h"
#include "slam/dense_lm_solver.h"
#include "slam/factor_collection.h"
#include "slam/optimizer_state.h"
#include "slam/pose_manifold.h"

namespace bbc {

using optimizer_internal::CollectFixedPointFactors;
using optimizer_internal::CollectPointFactors;
using optimizer_internal::CollectRelativeFactors;
using optimizer_internal::CollectWeightPriors;
using optimizer_internal::DenseSolveResult;
using optimizer_internal::Factor;
using optimizer_internal::FeasibilityGuard;
using optimizer_internal::MakeLoss;
using optimizer_internal::MarginalPriorAsFactor;
using optimizer_internal::SolveDense;

// ---- OptimizerOptions ----

void OptimizerOptions::Visit(OptionsVisitor& v) {
  v.Field("window", window);
  v.Field("relative_sigma", relative_sigma);
  v.Field("sparse_sigma", sparse_sigma);
  v.Field("reprojection_sigma_px", reprojection_sigma_px);
  v.Field("prior_information", prior_information);
  v.Field("robust_loss", robust_loss);
  v.Field("huber_delta", huber_delta);
  v.Field("min_confidence", min_confidence);
  v.Field("lba_min_confidence", lba_min_confidence);
  v.Field("gba_weight_pass", gba_weight_pass);
  v.Field("relative_gate", relative_gate);
  v.Field("lba_relative_gate", lba_relative_gate);
  v.Field("max_cell_depth_ratio", max_cell_depth_ratio);
  v.Field("min_overlap", min_overlap);
  v.Field("overlap_probes", overlap_probes);
  v.Field("max_neighbours", max_neighbours);
  v.Field("scale_anchor_sigma", scale_anchor_sigma);
  v.Field("scale_anchor_keyframes", scale_anchor_keyframes);
  v.Field("point_prior_sigma", point_prior_sigma);
  v.Field("sensor_depth_sigma", sensor_depth_sigma);
  v.Field("max_iterations", max_iterations);
  v.Field("num_threads", num_threads);
  v.Field("function_tolerance", function_tolerance);
  v.Field("lba_solver", lba_solver);
  v.Field("marginalize", marginalize);
  v.Field("max_prior_points", max_prior_points);
}

// Every number has a range that keeps a solve's memory and time bounded (docs/reliability.md).
std::string OptimizerOptions::Validate() const {
  return Validator("")
      .InRange("window", window, 2, 64)
      .InRange("relative_sigma", relative_sigma, 1e-6, 1e3)
      .InRange("sparse_sigma", sparse_sigma, 1e-6, 1e3)
      .InRange("reprojection_sigma_px", reprojection_sigma_px, 1e-4, 1e3)
      .InRange("prior_information", prior_information, 1e-12, 1e12)
      .InRange("huber_delta", huber_delta, 1e-3, 1e3)
      .InRange("scale_anchor_sigma", scale_anchor_sigma, 0.0, 1e3)
      .InRange("point_prior_sigma", point_prior_sigma, 0.0, 1e3)
      .InRange("sensor_depth_sigma", sensor_depth_sigma, 0.0, 1.0)
      .Require(max_cell_depth_ratio == 0 || (max_cell_depth_ratio >= 1 && max_cell_depth_ratio <= 100), "max_cell_depth_ratio",
               max_cell_depth_ratio, "must be 0 or in [1, 100]")
      .OneOf("robust_loss", robust_loss, {"huber", "cauchy", "none"})
      .InRange("min_confidence", min_confidence, 0.0, 1e6)
      .InRange("lba_min_confidence", lba_min_confidence, -1.0, 1e6)
      .InRange("lba_relative_gate", lba_relative_gate, -1.0, 1e3)
      .InRange("min_overlap", min_overlap, 0.0, 1.0)
      .InRange("relative_gate", relative_gate, 0.0, 1e3)
      .InRange("max_prior_points", max_prior_points, 0, 1000)
      .InRange("max_neighbours", max_neighbours, 0, 64)
      .InRange("scale_anchor_keyframes", scale_anchor_keyframes, 1, 64)
      .InRange("overlap_probes", overlap_probes, 1, 100000)
      .InRange("max_iterations", max_iterations, 1, 1000)
      .Require(function_tolerance >= 0 && function_tolerance < 1, "function_tolerance", function_tolerance, "must be in [0, 1)")
      .InRange("num_threads", num_threads, 1, 64)
      .OneOf("lba_solver", lba_solver, {"dense", "ceres"})
      .message();
}

// ---- DepthWeightOptimizer ----

DepthWeightOptimizer::DepthWeightOptimizer(const OptimizerOptions& options) : options_(options) {
  const std::string message = options.Validate();
  BBC_CHECK(message.empty()) << "DepthWeightOptimizer: " << message;
}

DepthWeightOptimizer::~DepthWeightOptimizer() = default;

double* DepthWeightOptimizer::PriorBlockData(const PriorBlockRef& ref) {
  if (ref.point >= 0) return points_.at(static_cast<size_t>(ref.point)).position.data();
  State& s = Find(ref.keyframe_id);
  return ref.pose ? s.pose : s.keyframe.weights.data();
}

DepthWeightOptimizer::State& DepthWeightOptimizer::Find(int64_t id) {
  const auto it = by_id_.find(id);
  BBC_CHECK(it != by_id_.end()) << "DepthWeightOptimizer: no keyframe " << id;
  return *it->second;
}

const DepthWeightOptimizer::State& DepthWeightOptimizer::Find(int64_t id) const {
  const auto it = by_id_.find(id);
  BBC_CHECK(it != by_id_.end()) << "DepthWeightOptimizer: no keyframe " << id;
  return *it->second;
}

// The gauge: the oldest keyframe held (the first one, unless it was removed).
bool DepthWeightOptimizer::PoseFixed(const State& s) const { return !keyframes_.empty() && &s == keyframes_.front().get(); }

void DepthWeightOptimizer::AddKeyframe(const Keyframe& keyframe) {
  BBC_CHECK(by_id_.count(keyframe.id) == 0) << "AddKeyframe: duplicate keyframe id " << keyframe.id;
  BBC_CHECK(keyframe.basis_depth != nullptr) << "AddKeyframe: keyframe " << keyframe.id << " has no BasisDepth";
  const BasisDepth& bd = *keyframe.basis_depth;
  BBC_CHECK(bd.num_bases() > 0 && bd.num_bases() <= kMaxFactorBases)
      << "AddKeyframe: keyframe " << keyframe.id << " has " << bd.num_bases() << " bases";
  BBC_CHECK(keyframe.camera.width() == bd.size().width && keyframe.camera.height() == bd.size().height)
      << "AddKeyframe: keyframe " << keyframe.id << ": camera " << keyframe.camera.width() << "×" << keyframe.camera.height()
      << " but bases " << bd.size().width << "×" << bd.size().height;
  BBC_CHECK_EQ(keyframe.weights.size(), bd.num_bases()) << "AddKeyframe: keyframe " << keyframe.id << " weights";
  BBC_CHECK(keyframe.weights.allFinite()) << "AddKeyframe: keyframe " << keyframe.id << " has non-finite weights";
  auto state = std::make_unique<State>();
  state->keyframe = keyframe;
  state->index = static_cast<int>(keyframes_.size());
  PoseToBlock(keyframe.T_cam_world, state->pose);
  state->interleaved = std::make_shared<const InterleavedBases>(bd);
  {
    std::vector<int> usable;
    Eigen::VectorXd values(bd.num_bases());
    for (size_t k = 0; k < keyframe.samples.size(); ++k) {
      const Eigen::Vector2d& p = keyframe.samples[k];
      if (!bd.Sample(p.x(), p.y(), values.data()) || !values.allFinite()) continue;
      const double min_confidence = options_.SampleMinConfidence();
      const double confidence = bd.SampleConfidence(p.x(), p.y());
      if (min_confidence > 0 && !(confidence >= min_confidence)) continue;
      usable.push_back(static_cast<int>(k));
      state->sample_strict.push_back(options_.min_confidence <= 0 || confidence >= options_.min_confidence);
    }
    state->sample_bases.resize(static_cast<Eigen::Index>(usable.size()), bd.num_bases());
    state->sample_rays.resize(3, static_cast<Eigen::Index>(usable.size()));
    for (size_t r = 0; r < usable.size(); ++r) {
      const Eigen::Vector2d& p = keyframe.samples[usable[r]];
      bd.Sample(p.x(), p.y(), values.data());
      state->sample_bases.row(static_cast<Eigen::Index>(r)) = values.transpose();
      state->sample_rays.col(static_cast<Eigen::Index>(r)) = keyframe.camera.Ray(p);
    }
  }
  by_id_[keyframe.id] = state.get();
  keyframes_.push_back(std::move(state));
  while (keyframes_.size() - window_begin_ > static_cast<size_t>(options_.window)) {
    if (options_.marginalize) {
      MarginalizeOldest();
      // Never solved again: its factor caches (an interleaved copy of the bases) go.
      State& left = *keyframes_[window_begin_];
      left.interleaved.reset();
      left.sample_bases.resize(0, left.sample_bases.cols());
      left.sample_strict.clear();
      left.sample_rays.resize(3, 0);
    }
    ++window_begin_;
  }
}

void DepthWeightOptimizer::SetMapPoints(std::vector<MapPoint> points) {
  for (const MapPoint& p : points) {
    BBC_CHECK(p.position.allFinite()) << "SetMapPoints: non-finite point";
    BBC_CHECK(p.depths.empty() || p.depths.size() == p.observations.size())
        << "SetMapPoints: " << p.depths.size() << " sensor depths for " << p.observations.size() << " observations";
    for (double d : p.depths) BBC_CHECK(d >= 0 && std::isfinite(d)) << "SetMapPoints: sensor depth " << d << ": must be >= 0";
  }
  int needed = 0;
  for (const PriorBlockRef& ref : prior_refs_) needed = std::max(needed, ref.point + 1);
  BBC_CHECK(static_cast<int>(points.size()) >= needed)
      << "SetMapPoints: " << points.size() << " points, but the marginal prior refers to point " << needed - 1
      << " (keep earlier points at their indices)";
  points_ = std::move(points);
  point_priors_.clear();
  for (const MapPoint& p : points_) point_priors_.push_back(p.position);
}

std::vector<Keyframe> DepthWeightOptimizer::keyframes() const {
  std::vector<Keyframe> out;
  for (const auto& s : keyframes_) out.push_back(s->keyframe);
  return out;
}

const Keyframe& DepthWeightOptimizer::keyframe(int64_t id) const { return Find(id).keyframe; }

std::vector<int64_t> DepthWeightOptimizer::window_ids() const {
  std::vector<int64_t> ids;
  for (size_t k = window_begin_; k < keyframes_.size(); ++k) ids.push_back(keyframes_[k]->keyframe.id);
  return ids;
}

SolveSummary DepthWeightOptimizer::FitWeightsToPoints(int64_t keyframe_id, const WeightFitOptions& fit_options) {
  State& s = Find(keyframe_id);
  const Keyframe& kf = s.keyframe;
  const BasisDepth& bd = *kf.basis_depth;
  SolveSummary summary;
  const Timer timer;
  std::vector<SparseDepthPoint> points;
  for (const MapPoint& p : points_) {
    for (const auto& [id, pixel] : p.observations) {
      if (id != keyframe_id) continue;
      const double depth = (kf.T_cam_world * p.position).z();
      if (!(depth >= kMinPointDepth) || !kf.camera.Contains(pixel)) continue;
      if (fit_options.min_confidence > 0 && !(bd.SampleConfidence(pixel.x(), pixel.y()) >= fit_options.min_confidence)) continue;
      points.push_back({static_cast<float>(pixel.x()), static_cast<float>(pixel.y()), static_cast<float>(depth)});
    }
  }
  summary.residual_blocks = static_cast<int>(points.size());
  if (static_cast<int>(points.size()) < bd.num_bases()) {
    summary.termination = "not run";
    summary.message = std::to_string(points.size()) + " usable points for " + std::to_string(bd.num_bases()) +
                      " bases in keyframe " + std::to_string(keyframe_id);
    return summary;
  }
  const WeightFit fit = FitWeights(bd, points, fit_options);
  if (!fit.weights.allFinite() || fit.used < bd.num_bases()) {
    summary.termination = "failed";
    summary.message = "the fit of keyframe " + std::to_string(keyframe_id) + " is not usable";
    return summary;
  }
  s.keyframe.weights = fit.weights;
  summary.ok = true;
  summary.termination = "converged";
  summary.final_cost = 0.5 * fit.rms * fit.rms * fit.used;
  summary.seconds = timer.ElapsedSeconds();
  return summary;
}

namespace {

// A factor whose rows go through the robust loss inside it (ApplyRobustLossPerRow), for a
// host's problem whose loss ownership is not ours to know.
class RobustRows : public ceres::CostFunction {
 public:
  RobustRows(std::unique_ptr<ceres::CostFunction> inner, std::shared_ptr<const ceres::LossFunction> loss)
      : inner_(std::move(inner)), loss_(std::move(loss)) {
    set_num_residuals(inner_->num_residuals());
    *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!inner_->Evaluate(parameters, residuals, jacobians)) return false;
    ApplyRobustLossPerRow(*loss_, num_residuals(), parameter_block_sizes(), residuals, jacobians);
    return true;
  }

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  std::shared_ptr<const ceres::LossFunction> loss_;
};

}  // namespace

void DepthWeightOptimizer::SetPose(int64_t id, const Pose& T_cam_world) {
  State& s = Find(id);
  BBC_CHECK(T_cam_world.IsFinite())
      << "SetPose: keyframe " << id << ": non-finite pose";
  s.keyframe.T_cam_world = T_cam_world;
  PoseToBlock(T_cam_world, s.pose);
}

void DepthWeightOptimizer::Correct(const std::map<int64_t, Pose>& poses, const std::map<int, Eigen::Vector3d>& points) {
  for (const auto& [id, T] : poses) {
    Find(id);
    BBC_CHECK(T.IsFinite()) << "Correct: keyframe " << id << ": non-finite pose";
  }
  for (const auto& [index, X] : points) BBC_CHECK(X.allFinite()) << "Correct: map point " << index << " is not finite";
  // The estimate before, per block.
  std::map<int64_t, Pose> old_poses;
  for (const auto& [id, T] : poses) old_poses[id] = Find(id).keyframe.T_cam_world;
  std::map<int, Eigen::Vector3d> old_points;
  for (const auto& [index, X] : points) {
    if (index >= 0 && index < static_cast<int>(points_.size())) old_points[index] = points_[static_cast<size_t>(index)].position;
  }
  if (prior_) {
    // 1. The prior in the corrected world: S, the world transform of the oldest corrected window
    // keyframe (T_new = T_old · S⁻¹), applied to it exactly (to its own first order): a pose
    // block's x₀ becomes x₀ · S⁻¹ and its Jacobian [J_t, J_φ] becomes [J_t, J_φ − 2 J_t [c]×],
    // c = R₀ R_Sᵀ t_S (x_old ⊟ x₀ = [δt − 2 [c]× δφ, δφ] for δ = x_new ⊟ x₀': Ceres's
    // quaternion tangent δφ is half the rotation vector); a point's x₀ becomes S x₀ and its
    // Jacobian J R_Sᵀ; weights are unchanged.
    std::optional<Pose> S;
    for (size_t k = window_begin_; k < keyframes_.size() && !S; ++k) {
      const auto it = poses.find(keyframes_[k]->keyframe.id);
      if (it != poses.end()) S = it->second.Inverse() * old_poses.at(it->first);
    }
    if (S) {
      const Eigen::Matrix3d R_s = S->R();
      const Eigen::Vector3d t_s = S->translation();
      for (size_t j = 0, offset = 0; j < prior_->blocks.size(); offset += static_cast<size_t>(prior_->blocks[j].tangent_size()), ++j) {
        PriorBlock& block = prior_->blocks[j];
        const PriorBlockRef& ref = prior_refs_[j];
        const Eigen::Index o = static_cast<Eigen::Index>(offset);
        if (ref.point >= 0) {
          block.x0 = R_s * block.x0 + t_s;
          prior_->J0.middleCols(o, 3) = (prior_->J0.middleCols(o, 3) * R_s.transpose()).eval();
        } else if (ref.pose) {
          const Pose T0 = PoseFromBlock(block.x0.data());
          const Pose T0_new = T0 * S->Inverse();
          PoseToBlock(T0_new, block.x0.data());
          const Eigen::Vector3d c = T0_new.R() * t_s;
          Eigen::Matrix3d skew;
          skew << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0;
          prior_->J0.middleCols(o + 3, 3) -= (2.0 * prior_->J0.middleCols(o, 3) * skew).eval();
        }
      }
      // What is left of each block's correction is what S does not explain.
      for (auto& [id, T] : old_poses) T = T * S->Inverse();
      for (auto& [index, X] : old_points) X = *S * X;
    }
  }
  for (const auto& [id, T] : poses) {
    State& s = Find(id);
    SetPose(id, T);
    if (!prior_) continue;
    double old_block[kPoseSize];
    PoseToBlock(old_poses.at(id), old_block);
    for (size_t j = 0; j < prior_refs_.size(); ++j) {
      if (prior_refs_[j].point >= 0 || !prior_refs_[j].pose || prior_refs_[j].keyframe_id != id) continue;
      // 2. The rest block by block: t₀ + t_new − t_old, q₀ q_old⁻¹ q_new, so that
      // x_new ⊟ x₀' = x_old ⊟ x₀ (PoseMinus).
      Eigen::VectorXd& x0 = prior_->blocks[j].x0;
      for (int k = 0; k < 3; ++k) x0[k] += s.pose[k] - old_block[k];
      const Eigen::Quaterniond q0(x0[6], x0[3], x0[4], x0[5]);
      const Eigen::Quaterniond q_old(old_block[6], old_block[3], old_block[4], old_block[5]);
      const Eigen::Quaterniond q_new(s.pose[6], s.pose[3], s.pose[4], s.pose[5]);
      const Eigen::Quaterniond q = (q0 * q_old.conjugate() * q_new).normalized();
      x0[3] = q.x(), x0[4] = q.y(), x0[5] = q.z(), x0[6] = q.w();
    }
  }
  for (const auto& [index, X] : points) {
    if (index < 0 || index >= static_cast<int>(points_.size())) continue;
    const Eigen::Vector3d shift = X - old_points.at(index);
    points_[static_cast<size_t>(index)].position = X;
    point_priors_[static_cast<size_t>(index)] = X;
    if (!prior_) continue;
    for (size_t j = 0; j < prior_refs_.size(); ++j) {
      if (prior_refs_[j].point == index) prior_->blocks[j].x0 += shift;
    }
  }
}

void DepthWeightOptimizer::RemoveKeyframe(int64_t id) {
  State& s = Find(id);
  size_t k = 0;
  while (keyframes_[k].get() != &s) ++k;
  if (k >= window_begin_ && prior_) {
    // The prior's blocks of this keyframe go first, the others after, in tangent columns.
    std::vector<int> removed, kept;
    for (size_t j = 0; j < prior_refs_.size(); ++j) {
      (prior_refs_[j].point < 0 && prior_refs_[j].keyframe_id == id ? removed : kept).push_back(static_cast<int>(j));
    }
    if (!removed.empty()) {
      std::vector<int> offsets(prior_->blocks.size());
      for (size_t j = 0, offset = 0; j < prior_->blocks.size(); ++j) {
        offsets[j] = static_cast<int>(offset);
        offset += static_cast<size_t>(prior_->blocks[j].tangent_size());
      }
      std::vector<int> order = removed;
      order.insert(order.end(), kept.begin(), kept.end());
      Eigen::MatrixXd J(prior_->J0.rows(), prior_->J0.cols());
      int column = 0, marginalized = 0;
      std::vector<PriorBlock> kept_blocks;
      std::vector<PriorBlockRef> kept_refs;
      for (size_t i = 0; i < order.size(); ++i) {
        const int j = order[i];
        const int size = prior_->blocks[static_cast<size_t>(j)].tangent_size();
        J.middleCols(column, size) = prior_->J0.middleCols(offsets[static_cast<size_t>(j)], size);
        column += size;
        if (i < removed.size()) {
          marginalized += size;
        } else {
          kept_blocks.push_back(prior_->blocks[static_cast<size_t>(j)]);
          kept_refs.push_back(prior_refs_[static_cast<size_t>(j)]);
        }
      }
      if (kept_blocks.empty()) {
        prior_.reset();
        prior_refs_.clear();
      } else {
        // The prior ½|r₀ + J₀ δ|² is a Gaussian in δ: its marginal over the kept blocks.
        MarginalPrior reduced = Marginalize(J.transpose() * J, J.transpose() * prior_->r0, marginalized, kept_blocks);
        if (reduced.J0.rows() > 0) {
          prior_ = std::move(reduced);
          prior_refs_ = std::move(kept_refs);
        } else {
          prior_.reset();
          prior_refs_.clear();
        }
      }
    }
  }
  by_id_.erase(id);
  keyframes_.erase(keyframes_.begin() + static_cast<std::ptrdiff_t>(k));
  if (k < window_begin_) --window_begin_;
}

void DepthWeightOptimizer::ReadHostBlocks(const HostBlocks& host) {
  for (size_t k = window_begin_; k < keyframes_.size(); ++k) {
    State& s = *keyframes_[k];
    const double* block = host.pose ? host.pose(s.keyframe.id) : nullptr;
    if (block == nullptr) continue;
    SetPose(s.keyframe.id, host.T_body_cam ? CameraPoseFromBodyBlock(block, *host.T_body_cam) : PoseFromBlock(block));
  }
  for (size_t k = 0; k < points_.size(); ++k) {
    const double* block = host.point ? host.point(static_cast<int>(k)) : nullptr;
    if (block == nullptr) continue;
    const Eigen::Vector3d x(block[0], block[1], block[2]);
    BBC_CHECK(x.allFinite()) << "ReadHostBlocks: map point " << k << " is not finite";
    points_[k].position = x;
  }
}

int DepthWeightOptimizer::AddFactorsToProblem(ceres::Problem* problem, const HostBlocks& host) {
  BBC_CHECK(problem != nullptr) << "AddFactorsToProblem: no problem";
  // Start from the host's values, so that the factors' selection (overlap, gates) is made there.
  ReadHostBlocks(host);
  std::vector<State*> solved;
  for (size_t k = window_begin_; k < keyframes_.size(); ++k) solved.push_back(keyframes_[k].get());
  if (solved.empty()) return 0;
  const std::shared_ptr<const ceres::LossFunction> loss(MakeLoss(options_));
  std::vector<Factor> factors;
  CollectRelativeFactors<State*>(solved, nullptr, /*fixed_poses=*/false, options_, loss, &factors);
  CollectPointFactors<State*>(solved, nullptr, points_, /*reprojection=*/false, options_, &factors);
  CollectWeightPriors<State*>(solved, options_, &factors);
  if (prior_ && host.marginal_prior) {
    factors.push_back(MarginalPriorAsFactor(*prior_, prior_refs_, [&](const PriorBlockRef& ref) { return PriorBlockData(ref); }));
  }
  // Our blocks → the host's where it has them; ours are added constant.
  std::map<const double*, double*> to_host;
  std::set<double*> own_poses, own_points, host_poses;
  for (State* s : solved) {
    double* block = host.pose ? host.pose(s->keyframe.id) : nullptr;
    if (block) {
      to_host[s->pose] = block;
      host_poses.insert(block);
    } else {
      own_poses.insert(s->pose);
    }
  }
  for (size_t k = 0; k < points_.size(); ++k) {
    double* block = host.point ? host.point(static_cast<int>(k)) : nullptr;
    if (block) to_host[points_[k].position.data()] = block;
    else own_points.insert(points_[k].position.data());
  }
  int added = 0;
  for (Factor& f : factors) {
    std::vector<double*> blocks = f.blocks;
    for (double*& b : blocks) {
      const auto it = to_host.find(b);
      if (it != to_host.end()) b = it->second;
    }
    std::unique_ptr<ceres::CostFunction> cost = std::move(f.cost);
    if (f.robust && loss) cost = std::make_unique<RobustRows>(std::move(cost), loss);
    if (f.feasible) cost = std::make_unique<FeasibilityGuard>(std::move(cost), f.feasible);
    if (host.T_body_cam) {
      // The host's pose blocks are body poses: the factor sees the camera's (slam/body_pose.h).
      std::vector<bool> is_body(blocks.size());
      for (size_t k = 0; k < blocks.size(); ++k) is_body[k] = host_poses.count(blocks[k]) > 0;
      if (std::find(is_body.begin(), is_body.end(), true) != is_body.end()) {
        cost = std::make_unique<BodyPoseCost>(std::move(cost), std::move(is_body), *host.T_body_cam);
      }
    }
    problem->AddResidualBlock(cost.release(), nullptr, blocks);
    ++added;
  }
  for (double* block : own_poses) {
    if (!problem->HasParameterBlock(block)) continue;
    problem->SetManifold(block, new PoseManifold);
    problem->SetParameterBlockConstant(block);
  }
  for (double* block : own_points) {
    if (problem->HasParameterBlock(block)) problem->SetParameterBlockConstant(block);
  }
  return added;
}

SolveSummary DepthWeightOptimizer::LocalBundleAdjust() { return Solve(Mode::kLocal); }

SolveSummary DepthWeightOptimizer::GlobalBundleAdjust(bool with_points) {
  SolveSummary s = Solve(with_points ? Mode::kGlobalWithPoints : Mode::kGlobal);
  if (!s.ok || !options_.gba_weight_pass) return s;
  // LBA's rows on GBA's poses (docs/design.md, "The bases' room"); its failure leaves GBA's.
  const SolveSummary pass = Solve(Mode::kLocal);
  s.seconds += pass.seconds;
  if (!pass.ok) s.message = "GBA's weight pass: " + pass.message;
  return s;
}

SolveSummary DepthWeightOptimizer::Solve(Mode mode) {
  const Timer timer;
  SolveSummary summary;
  const bool use_window = mode == Mode::kLocal || options_.marginalize;
  std::vector<State*> solved;
  for (size_t k = use_window ? window_begin_ : 0; k < keyframes_.size(); ++k) solved.push_back(keyframes_[k].get());
  if (solved.empty()) {
    summary.ok = true;
    summary.termination = "nothing to do";
    summary.message = "no keyframe";
    return summary;
  }

  const bool dense = mode == Mode::kLocal && options_.lba_solver == "dense";
  std::vector<Factor> factors;
  {
    // The dense solver applies the loss per row itself; Ceres's acts on whole blocks, so for
    // Ceres the relative factors apply it.
    const std::shared_ptr<const ceres::LossFunction> loss(dense ? nullptr : MakeLoss(options_));
    CollectRelativeFactors<State*>(solved, nullptr, mode == Mode::kLocal, options_, loss, &factors);
    if (mode == Mode::kLocal) {
      CollectFixedPointFactors<State*>(solved, points_, options_, loss, &factors);
    } else {
      CollectPointFactors<State*>(solved, nullptr, points_, mode == Mode::kGlobalWithPoints, options_, &factors);
    }
  }
  const bool with_prior = use_window && prior_.has_value();
  if (factors.empty() && !with_prior) {
    summary.ok = true;
    summary.termination = "nothing to do";
    summary.message = "no overlapping pair, usable sample or map point observation in the solved keyframes";
    summary.seconds = timer.ElapsedSeconds();
    return summary;
  }

  // Values before the solve, restored when it fails.
  std::vector<std::vector<double>> saved_poses;
  std::vector<Eigen::VectorXd> saved_weights;
  std::vector<Eigen::Vector3d> saved_points;
  for (State* s : solved) {
    saved_poses.emplace_back(s->pose, s->pose + kPoseSize);
    saved_weights.push_back(s->keyframe.weights);
  }
  for (const MapPoint& p : points_) saved_points.push_back(p.position);

  bool usable = false;
  std::string solver_message;
  if (dense) {
    // The same problem as Ceres's below: the factors, a prior on every weight block and the
    // marginal prior, poses and points constant.
    CollectWeightPriors<State*>(solved, options_, &factors);
    std::vector<std::pair<double*, int>> variables;
    for (State* s : solved) variables.emplace_back(s->keyframe.weights.data(), static_cast<int>(s->keyframe.weights.size()));
    if (with_prior) factors.push_back(MarginalPriorAsFactor(*prior_, prior_refs_, [&](const PriorBlockRef& ref) { return PriorBlockData(ref); }));
    const std::unique_ptr<ceres::LossFunction> loss(MakeLoss(options_));
    const DenseSolveResult result =
        SolveDense(factors, variables, loss.get(), options_.max_iterations, options_.function_tolerance);
    summary.initial_cost = result.initial_cost;
    summary.final_cost = result.final_cost;
    summary.iterations = result.iterations;
    summary.termination = result.termination;
    summary.residual_blocks = static_cast<int>(factors.size());  // one residual block per factor
    for (const Factor& f : factors) summary.residuals += f.cost->num_residuals();
    usable = result.usable;
    solver_message = result.message;
  } else {
    ceres::Problem problem;
    // One loss shared by the robust blocks; the problem owns it once a block uses it.
    std::unique_ptr<ceres::LossFunction> loss(MakeLoss(options_));
    bool loss_used = false;
    // Reprojection views of each point in the solved keyframes; the marginal prior stands
    // for the views of keyframes that left, and counts as one.
    std::map<const double*, int> point_views;
    if (with_prior) {
      for (const PriorBlockRef& ref : prior_refs_) {
        if (ref.point >= 0) ++point_views[PriorBlockData(ref)];
      }
    }
    for (Factor& f : factors) {
      if (dynamic_cast<const ReprojectionFactor*>(f.cost.get())) ++point_views[f.blocks[1]];
      loss_used = loss_used || (f.robust && loss);
      ceres::CostFunction* cost = f.feasible ? new FeasibilityGuard(std::move(f.cost), f.feasible) : f.cost.release();
      problem.AddResidualBlock(cost, f.robust ? loss.get() : nullptr, f.blocks);
    }
    if (loss_used) loss.release();
    const double sqrt_info = std::sqrt(options_.prior_information);
    for (State* s : solved) {
      problem.AddResidualBlock(new PriorWeightFactor(s->keyframe.weights, sqrt_info), nullptr, s->keyframe.weights.data());
    }
    if (with_prior) {
      std::vector<double*> blocks;
      for (const PriorBlockRef& ref : prior_refs_) blocks.push_back(PriorBlockData(ref));
      problem.AddResidualBlock(new MarginalPriorFactor(*prior_), nullptr, blocks);
    }
    if (mode != Mode::kLocal && options_.scale_anchor_sigma > 0) {
      // The scale anchor: the distances from the first solved keyframe of a few others spread
      // evenly over the solved ones, the last solved one included.
      const Eigen::Vector3d c0 = solved.front()->keyframe.T_cam_world.Inverse().translation();
      std::vector<double*> blocks = {solved.front()->pose};
      std::vector<double> distances;
      const size_t others = solved.size() - 1, anchored = std::min<size_t>(others, static_cast<size_t>(options_.scale_anchor_keyframes));
      for (size_t a = 1; a <= anchored; ++a) {
        State* s = solved[(a * others + anchored - 1) / anchored];
        const double d = (s->keyframe.T_cam_world.Inverse().translation() - c0).norm();
        if (d < 1e-6) continue;  // |c − c₀| is not differentiable there
        blocks.push_back(s->pose);
        distances.push_back(d);
      }
      if (!distances.empty()) {
        problem.AddResidualBlock(new ScaleAnchorFactor(distances, options_.scale_anchor_sigma), nullptr, blocks);
      }
    }
    for (State* s : solved) {
      if (!problem.HasParameterBlock(s->pose)) continue;
      problem.SetManifold(s->pose, new PoseManifold);
      if (mode == Mode::kLocal || PoseFixed(*s)) problem.SetParameterBlockConstant(s->pose);
    }
    for (size_t k = 0; k < points_.size(); ++k) {
      double* block = points_[k].position.data();
      if (!problem.HasParameterBlock(block)) continue;
      if (mode != Mode::kGlobalWithPoints || point_views[block] < 2) {
        problem.SetParameterBlockConstant(block);
      } else if (options_.point_prior_sigma > 0 && !marginalized_points_.count(static_cast<int>(k))) {
        // A marginalized point's prior is in the marginal prior already.
        problem.AddResidualBlock(new PointPriorFactor(point_priors_[k], options_.point_prior_sigma), nullptr, block);
      }
    }

    ceres::Solver::Options solver_options;
    solver_options.max_num_iterations = options_.max_iterations;
    solver_options.function_tolerance = options_.function_tolerance;
    solver_options.num_threads = options_.num_threads;
    solver_options.logging_type = ceres::SILENT;
    if (mode == Mode::kLocal) {
      solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    } else if (mode == Mode::kGlobal) {
      solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    } else {
      solver_options.linear_solver_type = ceres::SPARSE_SCHUR;
    }
    ceres::Solver::Summary ceres_summary;
    ceres::Solve(solver_options, &problem, &ceres_summary);

    summary.initial_cost = ceres_summary.initial_cost;
    summary.final_cost = ceres_summary.final_cost;
    summary.iterations = ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
    summary.termination = ceres::TerminationTypeToString(ceres_summary.termination_type);
    summary.residual_blocks = problem.NumResidualBlocks();
    summary.residuals = problem.NumResiduals();
    usable = ceres_summary.IsSolutionUsable();
    solver_message = ceres_summary.message;
  }
  bool finite = std::isfinite(summary.final_cost);
  for (State* s : solved) finite = finite && s->keyframe.weights.allFinite() && Eigen::Map<Eigen::VectorXd>(s->pose, kPoseSize).allFinite();
  for (const MapPoint& p : points_) finite = finite && p.position.allFinite();
  summary.ok = usable && finite;
  summary.message = summary.ok ? "" : (finite ? solver_message : "non-finite estimate: " + solver_message);
  if (!summary.ok) {
    for (size_t k = 0; k < solved.size(); ++k) {
      std::copy(saved_poses[k].begin(), saved_poses[k].end(), solved[k]->pose);
      solved[k]->keyframe.weights = saved_weights[k];
    }
    for (size_t k = 0; k < points_.size(); ++k) points_[k].position = saved_points[k];
  }
  for (State* s : solved) {
    s->keyframe.T_cam_world = PoseFromBlock(s->pose);
    PoseToBlock(s->keyframe.T_cam_world, s->pose);
  }
  summary.seconds = timer.ElapsedSeconds();
  return summary;
}

}  // namespace bbc
