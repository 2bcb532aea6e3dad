#include "slam/optimizer.h"

#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <sstream>

#include "common/check.h"
#include "common/timer.h"
#include "slam/pose_manifold.h"

namespace bbc {

struct DepthWeightOptimizer::State {
  Keyframe keyframe;
  // The pose parameter block [t, q] (pose_manifold.h); keyframe.weights is the weight block.
  double pose[kPoseSize];
  int index = 0;
  // For LBA's relative factors (FixedPoseRelativeDepthFactor), fixed for the keyframe's life:
  // its bases interleaved, and at its usable samples (inside, finite bases, confident) the
  // bases as rows and the rays π⁻¹(p).
  std::shared_ptr<const InterleavedBases> interleaved;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> sample_bases;
  Eigen::Matrix3Xd sample_rays;
};

namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr double kMinDepth = 1e-3;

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
bool PointInFront(double const* const* parameters) {
  return TransformToCamera(parameters[0], Eigen::Map<const Eigen::Vector3d>(parameters[1])).z() >= kMinDepth;
}

// The robust loss on whitened residuals; nullptr for "none".
ceres::LossFunction* MakeLoss(const OptimizerOptions& options) {
  if (options.robust_loss == "huber") return new ceres::HuberLoss(options.huber_delta);
  if (options.robust_loss == "cauchy") return new ceres::CauchyLoss(options.huber_delta);
  return nullptr;
}

// The factor options of the relative (`relative`) or the sparse depth factors.
DepthFactorOptions DepthOptions(bool relative, const OptimizerOptions& options) {
  DepthFactorOptions d;
  d.sigma = relative ? options.relative_sigma : options.sparse_sigma;
  d.max_cell_depth_ratio = relative ? options.max_cell_depth_ratio : 0.0;
  d.min_confidence = options.min_confidence;
  d.min_depth = kMinDepth;
  return d;
}

// Whether `sample` of a keyframe has a usable depth (confident, inside, positive), and its
// point in the camera frame.
bool SamplePoint(const Keyframe& kf, const Eigen::Vector2d& sample, double min_confidence, Eigen::Vector3d* point_in_cam) {
  const BasisDepth& bd = *kf.basis_depth;
  if (min_confidence > 0 && !(bd.SampleConfidence(sample.x(), sample.y()) >= min_confidence)) return false;
  double values[kMaxFactorBases];
  if (!bd.Sample(sample.x(), sample.y(), values)) return false;
  const double depth = Eigen::Map<const Eigen::VectorXd>(values, bd.num_bases()).dot(kf.weights);
  if (!std::isfinite(depth) || depth < kMinDepth) return false;
  *point_in_cam = kf.camera.Unproject(sample, depth);
  return true;
}

// The share of i's usable samples (at most `probes`, evenly spread) landing inside j with
// positive depth, at the current estimate.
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
    if (point_in_j.z() >= kMinDepth && j.camera.Contains(j.camera.Project(point_in_j))) ++landed;
  }
  return usable > 0 ? static_cast<double>(landed) / usable : 0.0;
}

// Every residual block's value and ambient Jacobians at `blocks`.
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

}  // namespace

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
  v.Field("relative_gate", relative_gate);
  v.Field("max_cell_depth_ratio", max_cell_depth_ratio);
  v.Field("min_overlap", min_overlap);
  v.Field("overlap_probes", overlap_probes);
  v.Field("max_neighbours", max_neighbours);
  v.Field("scale_anchor_sigma", scale_anchor_sigma);
  v.Field("scale_anchor_keyframes", scale_anchor_keyframes);
  v.Field("point_prior_sigma", point_prior_sigma);
  v.Field("max_iterations", max_iterations);
  v.Field("num_threads", num_threads);
  v.Field("function_tolerance", function_tolerance);
  v.Field("lba_solver", lba_solver);
  v.Field("marginalize", marginalize);
  v.Field("max_prior_points", max_prior_points);
}

std::string OptimizerOptions::Validate() const {
  std::ostringstream s;
  const auto positive = [&](const char* name, double v) {
    if (s.tellp() == 0 && !(v > 0 && std::isfinite(v))) s << name << " = " << v << ": must be > 0";
  };
  if (window < 2) s << "window = " << window << ": must be >= 2";
  positive("relative_sigma", relative_sigma);
  positive("sparse_sigma", sparse_sigma);
  positive("reprojection_sigma_px", reprojection_sigma_px);
  positive("prior_information", prior_information);
  positive("huber_delta", huber_delta);
  if (s.tellp() == 0 && !(scale_anchor_sigma >= 0)) s << "scale_anchor_sigma = " << scale_anchor_sigma << ": must be >= 0";
  if (s.tellp() == 0 && !(point_prior_sigma >= 0)) s << "point_prior_sigma = " << point_prior_sigma << ": must be >= 0";
  if (s.tellp() == 0 && !(max_cell_depth_ratio == 0 || max_cell_depth_ratio >= 1)) {
    s << "max_cell_depth_ratio = " << max_cell_depth_ratio << ": must be 0 or >= 1";
  }
  if (s.tellp() != 0) return s.str();
  if (robust_loss != "huber" && robust_loss != "cauchy" && robust_loss != "none") {
    s << "robust_loss = \"" << robust_loss << "\": must be huber, cauchy or none";
  } else if (!(min_confidence >= 0)) {
    s << "min_confidence = " << min_confidence << ": must be >= 0";
  } else if (!(min_overlap >= 0 && min_overlap <= 1)) {
    s << "min_overlap = " << min_overlap << ": must be in [0, 1]";
  } else if (!(relative_gate >= 0)) {
    s << "relative_gate = " << relative_gate << ": must be >= 0";
  } else if (max_prior_points < 0) {
    s << "max_prior_points = " << max_prior_points << ": must be >= 0";
  } else if (max_neighbours < 0) {
    s << "max_neighbours = " << max_neighbours << ": must be >= 0";
  } else if (scale_anchor_keyframes < 1) {
    s << "scale_anchor_keyframes = " << scale_anchor_keyframes << ": must be >= 1";
  } else if (overlap_probes < 1) {
    s << "overlap_probes = " << overlap_probes << ": must be >= 1";
  } else if (max_iterations < 1) {
    s << "max_iterations = " << max_iterations << ": must be >= 1";
  } else if (!(function_tolerance >= 0 && function_tolerance < 1)) {
    s << "function_tolerance = " << function_tolerance << ": must be in [0, 1)";
  } else if (num_threads < 1) {
    s << "num_threads = " << num_threads << ": must be >= 1";
  } else if (lba_solver != "dense" && lba_solver != "ceres") {
    s << "lba_solver = \"" << lba_solver << "\": must be dense or ceres";
  }
  return s.str();
}

// ---- ReprojectionFactor ----

ReprojectionFactor::ReprojectionFactor(const PinholeCamera& camera, const Eigen::Vector2d& observed, double sigma_px)
    : camera_(camera), observed_(observed), sigma_px_(sigma_px) {
  BBC_CHECK(sigma_px > 0) << "ReprojectionFactor: sigma_px = " << sigma_px << ": must be > 0";
  BBC_CHECK(observed.allFinite()) << "ReprojectionFactor: non-finite observation";
  set_num_residuals(2);
  *mutable_parameter_block_sizes() = {kPoseSize, 3};
}

bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Matrix<double, 3, kPoseSize> d_cam_d_pose;
  Eigen::Matrix3d d_cam_d_point;
  const Eigen::Vector3d point_in_cam =
      TransformToCamera(parameters[0], Eigen::Map<const Eigen::Vector3d>(parameters[1]), jacobians ? &d_cam_d_pose : nullptr,
                        jacobians ? &d_cam_d_point : nullptr);
  Eigen::Map<Eigen::Vector2d> r(residuals);
  if (!point_in_cam.allFinite() || !(point_in_cam.z() >= kMinDepth)) {
    r.setZero();
    if (jacobians && jacobians[0]) std::fill(jacobians[0], jacobians[0] + 2 * kPoseSize, 0.0);
    if (jacobians && jacobians[1]) std::fill(jacobians[1], jacobians[1] + 6, 0.0);
    return true;
  }
  const double inv_z = 1.0 / point_in_cam.z();
  r = (camera_.Project(point_in_cam) - observed_) / sigma_px_;
  if (!jacobians) return true;
  Eigen::Matrix<double, 2, 3> d_res_d_cam;
  d_res_d_cam << camera_.fx() * inv_z, 0, -camera_.fx() * point_in_cam.x() * inv_z * inv_z,  //
      0, camera_.fy() * inv_z, -camera_.fy() * point_in_cam.y() * inv_z * inv_z;
  d_res_d_cam /= sigma_px_;
  if (jacobians[0]) Eigen::Map<Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor>>{jacobians[0]} = d_res_d_cam * d_cam_d_pose;
  if (jacobians[1]) Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>{jacobians[1]} = d_res_d_cam * d_cam_d_point;
  return true;
}

// ---- ScaleAnchorFactor ----

ScaleAnchorFactor::ScaleAnchorFactor(std::vector<double> distances, double sigma)
    : distances_(std::move(distances)), sigma_(sigma) {
  BBC_CHECK(sigma > 0) << "ScaleAnchorFactor: sigma = " << sigma << ": must be > 0";
  BBC_CHECK(!distances_.empty()) << "ScaleAnchorFactor: no distance";
  set_num_residuals(static_cast<int>(distances_.size()));
  mutable_parameter_block_sizes()->assign(distances_.size() + 1, kPoseSize);
}

bool ScaleAnchorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int n = num_residuals();
  Eigen::Matrix<double, 3, kPoseSize> d_center0, d_center;
  const Eigen::Vector3d center0 = TransformToWorld(parameters[0], Eigen::Vector3d::Zero(), jacobians ? &d_center0 : nullptr);
  if (jacobians) {
    for (int k = 0; k <= n; ++k) {
      if (jacobians[k]) std::fill(jacobians[k], jacobians[k] + n * kPoseSize, 0.0);
    }
  }
  for (int k = 1; k <= n; ++k) {
    const Eigen::Vector3d delta = TransformToWorld(parameters[k], Eigen::Vector3d::Zero(), jacobians ? &d_center : nullptr) - center0;
    const double norm = delta.norm();
    residuals[k - 1] = (norm - distances_[k - 1]) / sigma_;
    if (!jacobians) continue;
    const Eigen::RowVector3d d_res_d_delta = norm > 0 ? Eigen::RowVector3d(delta.transpose() / (norm * sigma_)) : Eigen::RowVector3d::Zero();
    // Row k − 1 of the row-major n × 7 Jacobians.
    if (jacobians[0]) Eigen::Map<Eigen::Matrix<double, 1, kPoseSize>>{jacobians[0] + (k - 1) * kPoseSize} = -d_res_d_delta * d_center0;
    if (jacobians[k]) Eigen::Map<Eigen::Matrix<double, 1, kPoseSize>>{jacobians[k] + (k - 1) * kPoseSize} = d_res_d_delta * d_center;
  }
  return Eigen::Map<const Eigen::VectorXd>(residuals, n).allFinite();
}

// ---- PointPriorFactor ----

PointPriorFactor::PointPriorFactor(const Eigen::Vector3d& point0, double sigma) : point0_(point0), sigma_(sigma) {
  BBC_CHECK(sigma > 0) << "PointPriorFactor: sigma = " << sigma << ": must be > 0";
  set_num_residuals(3);
  *mutable_parameter_block_sizes() = {3};
}

bool PointPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Map<Eigen::Vector3d>{residuals} = (Eigen::Map<const Eigen::Vector3d>(parameters[0]) - point0_) / sigma_;
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>{jacobians[0]} = Eigen::Matrix3d::Identity() / sigma_;
  }
  return true;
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

bool DepthWeightOptimizer::PoseFixed(const State& s) const { return s.index == 0; }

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
      if (options_.min_confidence > 0 && !(bd.SampleConfidence(p.x(), p.y()) >= options_.min_confidence)) continue;
      usable.push_back(static_cast<int>(k));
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
      left.sample_rays.resize(3, 0);
    }
    ++window_begin_;
  }
}

void DepthWeightOptimizer::SetMapPoints(std::vector<MapPoint> points) {
  for (const MapPoint& p : points) BBC_CHECK(p.position.allFinite()) << "SetMapPoints: non-finite point";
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
      if (!(depth >= kMinDepth) || !kf.camera.Contains(pixel)) continue;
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

SolveSummary DepthWeightOptimizer::LocalBundleAdjust() { return Solve(Mode::kLocal); }

SolveSummary DepthWeightOptimizer::GlobalBundleAdjust(bool with_points) {
  return Solve(with_points ? Mode::kGlobalWithPoints : Mode::kGlobal);
}

namespace {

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

// Whether a relative row gets a residual: valid at the current estimate, and not far off
// there (occlusions and depth edges; relative_gate).
bool RowSelected(FixedPoseRelativeDepthFactor::RowStatus status, double residual, const OptimizerOptions& options) {
  if (status != FixedPoseRelativeDepthFactor::RowStatus::kValid) return false;
  return !(options.relative_gate > 0 && std::abs(residual) * options.relative_sigma > options.relative_gate);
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
  const DepthFactorOptions relative = DepthOptions(true, options);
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
        if (RowSelected(status, r, options)) rows.push_back(k);
      }
      if (rows.empty()) return;
      f.cost = all.Select(rows);
      f.blocks = {i->keyframe.weights.data(), j->keyframe.weights.data()};
    } else {
      const RelativeDepthPairFactor all(i->sample_bases, i->sample_rays, j->keyframe.basis_depth, j->interleaved, i->keyframe.camera,
                                        relative, loss);
      const double* params[4] = {i->pose, j->pose, w_i, w_j};
      for (int k = 0; k < all.num_residuals(); ++k) {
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
      if (!X.allFinite() || !(X.z() >= kMinDepth)) continue;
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
// asked, their reprojection factors; with `only`, just those of that keyframe.
template <class StatePtr>
void CollectPointFactors(const std::vector<StatePtr>& solved, const StatePtr only, std::vector<MapPoint>& points, bool reprojection,
                         const OptimizerOptions& options, std::vector<Factor>* out) {
  const DepthFactorOptions sparse = DepthOptions(false, options);
  std::map<int64_t, StatePtr> by_id;
  for (const StatePtr& s : solved) {
    if (!only || s == only) by_id[s->keyframe.id] = s;
  }
  for (MapPoint& point : points) {
    for (const auto& [id, pixel] : point.observations) {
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
        out->push_back(std::move(g));
      }
    }
  }
}

// The normal equations of factors whose variables are Euclidean blocks (LBA's weights), every
// other block constant: the robust loss applied per row by IRLS, the cost ½ Σ ρ(r²) as Ceres
// counts it. The buffers are sized once, so that a linearization allocates nothing.
class DenseNormalEquations {
 public:
  // `variables`: the variable blocks and their sizes, in the order of the unknowns.
  DenseNormalEquations(const std::vector<Factor>& factors, const std::vector<std::pair<double*, int>>& variables,
                       const ceres::LossFunction* loss)
      : loss_(loss) {
    std::map<const double*, std::pair<int, int>> layout;  // block → (offset, size)
    for (const auto& [block, size] : variables) {
      layout[block] = {size_, size};
      size_ += size;
    }
    size_t max_rows = 0, max_jacobian = 0, max_columns = 0;
    for (const Factor& f : factors) {
      Term t;
      t.factor = &f;
      t.params.assign(f.blocks.begin(), f.blocks.end());
      const size_t rows = static_cast<size_t>(f.cost->num_residuals());
      size_t jacobian = 0;
      for (const double* block : f.blocks) {
        const auto it = layout.find(block);
        t.offsets.push_back(it == layout.end() ? -1 : it->second.first);
        t.sizes.push_back(it == layout.end() ? 0 : it->second.second);
        jacobian += rows * static_cast<size_t>(t.sizes.back());
        t.columns += t.sizes.back();
      }
      max_columns = std::max(max_columns, static_cast<size_t>(t.columns));
      max_rows = std::max(max_rows, rows);
      max_jacobian = std::max(max_jacobian, jacobian);
      terms_.push_back(std::move(t));
    }
    residuals_.resize(max_rows);
    row_weights_.resize(max_rows);
    jacobians_.resize(max_jacobian);
    combined_.resize(max_jacobian);
    weighted_jacobian_.resize(max_jacobian);
    term_H_.resize(max_columns * max_columns);
    term_g_.resize(max_columns);
    // Each term's Jacobian pointers: the variable blocks into jacobians_, the others nullptr.
    for (Term& t : terms_) {
      size_t at = 0;
      for (size_t b = 0; b < t.offsets.size(); ++b) {
        t.jacobians.push_back(t.offsets[b] >= 0 ? jacobians_.data() + at : nullptr);
        at += static_cast<size_t>(t.factor->cost->num_residuals()) * static_cast<size_t>(t.sizes[b]);
      }
    }
  }

  int size() const { return size_; }
  int num_residual_blocks() const { return static_cast<int>(terms_.size()); }

  // At the current block values: the cost and, where H and g are given, H = Σ w JᵀJ and
  // g = Σ w Jᵀr with w = ρ'(r²) per robust row (1 otherwise), J over the variables. False
  // where a factor fails (an infeasible step) or gives a non-finite value.
  bool Linearize(double* cost, Eigen::MatrixXd* H, Eigen::VectorXd* g) {
    *cost = 0.0;
    if (H) {
      H->setZero(size_, size_);
      g->setZero(size_);
    }
    for (Term& t : terms_) {
      const ceres::CostFunction& c = *t.factor->cost;
      const int m = c.num_residuals();
      if (t.factor->feasible && !t.factor->feasible(t.params.data())) return false;
      if (!c.Evaluate(t.params.data(), residuals_.data(), H ? t.jacobians.data() : nullptr)) return false;
      const Eigen::Map<const Eigen::VectorXd> r(residuals_.data(), m);
      Eigen::Map<Eigen::VectorXd> w(row_weights_.data(), m);
      if (!r.allFinite()) return false;
      if (t.factor->robust && loss_) {
        for (int k = 0; k < m; ++k) {
          double rho[3];
          loss_->Evaluate(r[k] * r[k], rho);
          *cost += 0.5 * rho[0];
          w[k] = std::max(rho[1], 0.0);
        }
      } else {
        *cost += 0.5 * r.squaredNorm();
        w.setOnes();
      }
      if (!H) continue;
      // The variable blocks' Jacobians side by side (m × c), then one product for the term.
      const int columns = t.columns;
      Eigen::Map<RowMajorMatrix> J(combined_.data(), m, columns);
      Eigen::Map<RowMajorMatrix> wJ(weighted_jacobian_.data(), m, columns);
      for (size_t a = 0, at = 0; a < t.offsets.size(); ++a) {
        if (t.offsets[a] < 0) continue;
        J.middleCols(static_cast<Eigen::Index>(at), t.sizes[a]) = Eigen::Map<const RowMajorMatrix>(t.jacobians[a], m, t.sizes[a]);
        at += static_cast<size_t>(t.sizes[a]);
      }
      wJ = w.asDiagonal() * J;
      Eigen::Map<Eigen::MatrixXd> Hc(term_H_.data(), columns, columns);
      Eigen::Map<Eigen::VectorXd> gc(term_g_.data(), columns);
      Hc.noalias() = J.transpose() * wJ;
      gc.noalias() = wJ.transpose() * r;
      for (size_t a = 0, at_a = 0; a < t.offsets.size(); ++a) {
        if (t.offsets[a] < 0) continue;
        g->segment(t.offsets[a], t.sizes[a]) += gc.segment(static_cast<Eigen::Index>(at_a), t.sizes[a]);
        for (size_t b = 0, at_b = 0; b < t.offsets.size(); ++b) {
          if (t.offsets[b] < 0) continue;
          H->block(t.offsets[a], t.offsets[b], t.sizes[a], t.sizes[b]) +=
              Hc.block(static_cast<Eigen::Index>(at_a), static_cast<Eigen::Index>(at_b), t.sizes[a], t.sizes[b]);
          at_b += static_cast<size_t>(t.sizes[b]);
        }
        at_a += static_cast<size_t>(t.sizes[a]);
      }
    }
    return std::isfinite(*cost);
  }

 private:
  struct Term {
    const Factor* factor = nullptr;
    std::vector<const double*> params;
    // Per block: the offset among the unknowns (−1: constant), its size, its Jacobian buffer.
    std::vector<int> offsets, sizes;
    std::vector<double*> jacobians;
    // Σ sizes of the variable blocks.
    int columns = 0;
  };

  const ceres::LossFunction* loss_;
  int size_ = 0;
  std::vector<Term> terms_;
  std::vector<double> residuals_, row_weights_, jacobians_, combined_, weighted_jacobian_, term_H_, term_g_;
};

struct DenseSolveResult {
  double initial_cost = 0.0, final_cost = 0.0;
  int iterations = 0;
  std::string termination;
  bool usable = false;
  std::string message;
};

// Levenberg–Marquardt on the variables of `equations`, the values read from and written to
// the blocks of `variables`: (H + λ diag(H)) δ = −g by LDLT, a step accepted where the cost
// falls by at least 1e-3 of the model's prediction, λ updated as by Nielsen; stops as Ceres
// does (relative cost decrease `function_tolerance`, and Ceres's default step 1e-8 relative
// and gradient 1e-10).
DenseSolveResult SolveDense(DenseNormalEquations& equations, const std::vector<std::pair<double*, int>>& variables,
                            int max_iterations, double function_tolerance) {
  constexpr double kParameterTolerance = 1e-8, kGradientTolerance = 1e-10;
  constexpr double kMinRelativeDecrease = 1e-3, kMinDiagonal = 1e-6, kMaxDiagonal = 1e32;
  DenseSolveResult result;
  const int n = equations.size();
  Eigen::VectorXd x(n), x_new(n), g(n), g_new(n), delta(n), neg_g(n), H_delta(n);
  Eigen::MatrixXd H(n, n), H_new(n, n), A(n, n);
  Eigen::LDLT<Eigen::MatrixXd> ldlt(n);
  const auto gather = [&](Eigen::VectorXd* to) {
    int at = 0;
    for (const auto& [block, size] : variables) {
      to->segment(at, size) = Eigen::Map<const Eigen::VectorXd>(block, size);
      at += size;
    }
  };
  const auto scatter = [&](const Eigen::VectorXd& from) {
    int at = 0;
    for (const auto& [block, size] : variables) {
      Eigen::Map<Eigen::VectorXd>(block, size) = from.segment(at, size);
      at += size;
    }
  };
  gather(&x);
  double cost = 0.0;
  if (!equations.Linearize(&cost, &H, &g)) {
    result.termination = "FAILURE";
    result.message = "the residuals or Jacobians at the initial estimate could not be evaluated";
    return result;
  }
  result.initial_cost = result.final_cost = cost;
  result.usable = true;
  result.termination = "NO_CONVERGENCE";
  result.message = "maximum number of iterations reached";
  double lambda = 1e-4, nu = 2.0;  // Ceres's initial trust region radius 1e4 is λ = 1e-4
  while (result.iterations < max_iterations) {
    if (g.lpNorm<Eigen::Infinity>() <= kGradientTolerance) {
      result.termination = "CONVERGENCE";
      result.message = "gradient tolerance reached";
      break;
    }
    A = H;
    A.diagonal() += lambda * H.diagonal().cwiseMax(kMinDiagonal).cwiseMin(kMaxDiagonal);
    ldlt.compute(A);
    neg_g = -g;
    delta = ldlt.solve(neg_g);
    ++result.iterations;
    if (ldlt.info() != Eigen::Success || !delta.allFinite()) {
      lambda *= nu;
      nu *= 2.0;
      continue;
    }
    if (delta.norm() <= kParameterTolerance * (x.norm() + kParameterTolerance)) {
      result.termination = "CONVERGENCE";
      result.message = "parameter tolerance reached";
      break;
    }
    // The decrease the Gauss–Newton model predicts: −(gᵀδ + ½ δᵀHδ).
    H_delta.noalias() = H * delta;
    const double model_decrease = -(g.dot(delta) + 0.5 * delta.dot(H_delta));
    x_new = x + delta;
    scatter(x_new);
    double cost_new = 0.0;
    const bool evaluated = equations.Linearize(&cost_new, &H_new, &g_new);
    const double quality = evaluated && model_decrease > 0 ? (cost - cost_new) / model_decrease : -1.0;
    if (!(quality > kMinRelativeDecrease)) {
      scatter(x);
      lambda *= nu;
      nu *= 2.0;
      continue;
    }
    const double relative_decrease = (cost - cost_new) / std::max(cost, std::numeric_limits<double>::min());
    x.swap(x_new);
    H.swap(H_new);
    g.swap(g_new);
    cost = cost_new;
    lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * quality - 1.0, 3));
    nu = 2.0;
    if (relative_decrease <= function_tolerance) {
      result.termination = "CONVERGENCE";
      result.message = "function tolerance reached";
      break;
    }
  }
  result.final_cost = cost;
  return result;
}

}  // namespace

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
    const double sqrt_info = std::sqrt(options_.prior_information);
    std::vector<std::pair<double*, int>> variables;
    for (State* s : solved) {
      Factor f;
      f.cost = std::make_unique<PriorWeightFactor>(s->keyframe.weights, sqrt_info);
      f.blocks = {s->keyframe.weights.data()};
      factors.push_back(std::move(f));
      variables.emplace_back(s->keyframe.weights.data(), static_cast<int>(s->keyframe.weights.size()));
    }
    if (with_prior) factors.push_back(MarginalPriorAsFactor(*prior_, prior_refs_, [&](const PriorBlockRef& ref) { return PriorBlockData(ref); }));
    const std::unique_ptr<ceres::LossFunction> loss(MakeLoss(options_));
    DenseNormalEquations equations(factors, variables, loss.get());
    const DenseSolveResult result = SolveDense(equations, variables, options_.max_iterations, options_.function_tolerance);
    summary.initial_cost = result.initial_cost;
    summary.final_cost = result.final_cost;
    summary.iterations = result.iterations;
    summary.termination = result.termination;
    summary.residual_blocks = equations.num_residual_blocks();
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
      if (f.cost->parameter_block_sizes().size() == 2) ++point_views[f.blocks[1]];  // reprojection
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

void DepthWeightOptimizer::MarginalizeOldest() {
  State* leaving = keyframes_[window_begin_].get();
  std::vector<State*> window;
  for (size_t k = window_begin_; k < keyframes_.size(); ++k) window.push_back(keyframes_[k].get());

  // The factors touching the leaving keyframe and the old prior (the relative rows are
  // linearized straight into H below).
  std::vector<Factor> factors;
  CollectPointFactors<State*>(window, leaving, points_, /*reprojection=*/true, options_, &factors);
  {
    Factor f;
    f.cost = std::make_unique<PriorWeightFactor>(leaving->keyframe.weights, std::sqrt(options_.prior_information));
    f.blocks = std::vector<double*>{leaving->keyframe.weights.data()};
    factors.push_back(std::move(f));
  }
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
