#pragma once

// The depth-weight optimizer of docs/design.md, "The SLAM maths": local bundle adjustment (LBA, the basis
// weights of a sliding window of keyframes, poses constant), global bundle adjustment (GBA,
// poses and weights, optionally map points) and the marginalization of keyframes that leave
// the window into one marginal prior.
//
// State and its life cycle:
//  - AddKeyframe appends a keyframe to the window. When the window then holds more than
//    `window` keyframes, the oldest leaves it: with `marginalize` its pose and weight blocks
//    are marginalized (every factor touching them linearized at the current estimate, Schur
//    complement by Marginalize()) into the one MarginalPrior kept on the remaining window
//    blocks and on up to max_prior_points map points that the leaving keyframe observed and
//    the window still observes (the previous prior is part of the marginalized factors, so
//    the prior always stands for every keyframe that has left; a point of the prior that no
//    window keyframe observes any more is marginalized with its own prior). Other points are
//    held constant there. Keeping the shared points in the prior matters: held constant, the
//    sliding-window GBA's APE was well above the batch's in slam/optimizer_test.cc, with
//    them about the batch's (measured: docs/design.md, "SLAM side"). Without `marginalize`
//    the keyframe simply leaves and its factors are dropped. Keyframes that left keep their
//    last estimate and are never optimized again.
//  - LBA's factors are built for constant poses and points (FixedPoseRelativeDepthFactor,
//    FixedPointsDepthWeightFactor): the same residuals, a fraction of the work.
//  - Memory: each keyframe keeps an interleaved copy of its bases (W·H·N floats) and its
//    samples' bases and rays for the factors; with `marginalize` they are freed when the
//    keyframe is marginalized, without it (batch GBA solves every keyframe) they stay.
//  - LocalBundleAdjust(): weights of the window keyframes; poses and map points constant.
//    By default (lba_solver = "dense") a dense Levenberg–Marquardt on the few weights
//    (window · N unknowns) that accumulates the normal equations straight from the factors,
//    the robust loss applied per residual row as IRLS weights ρ'(r²); "ceres" hands the same
//    problem to Ceres. Both minimize the same cost and reach the same minimum.
//  - GlobalBundleAdjust(with_points): poses (the very first keyframe's pose fixed: gauge) and
//    weights, with points also their positions. What it solves depends on `marginalize`:
//      marginalize = false: every keyframe (the full batch problem);
//      marginalize = true:  the window keyframes only, with the marginal prior standing in for
//                           every keyframe that left (a sliding-window GBA); left keyframes
//                           keep their estimates.
//    Until the first keyframe has left both are the same problem.
//
// Factors (slam/factors.h): relative depth factors (the paper's Eq. (10)–(11)) between every
// ordered pair (i, j) of solved keyframes whose overlap (the share of i's samples that land
// inside j with positive depth) is at least min_overlap (optionally only i's max_neighbours
// best), one per sample of i that projects into j at the current estimate and is within
// relative_gate there (all samples of a pair form one Ceres residual block); a prior
// r = √info (ŵ − w) (Eq. (12)) on each solved weight block from its value before the solve;
// sparse depth factors z(T_i X_k) − D_i(x_k) (Eq. (9)) for each observation of a map point;
// in GBA, with points, reprojection factors and a prior on each point at the position
// SetMapPoints gave it (PointPriorFactor), and optionally a scale anchor (ScaleAnchorFactor,
// off by default), none of them the paper's. A relative factor's point whose bilinear cell
// in j spans a depth edge gives no residual (max_cell_depth_ratio). Reprojection is not
// robust (the front end rejects outlier tracks; a robust loss would let points slide and the
// depths shrink); relative and sparse depth factors go through the robust loss. Pixels below
// min_confidence give no factor. A step that would put a point behind a camera or a depth
// below zero is rejected (such factors would switch off and cost nothing).
//
// Where the code is (docs/design.md, "SLAM side"): this class's options and core in
// optimizer.cc; the point factors in point_factors.h; how keyframes and points become factors
// in factor_collection.h (internal, like the rest of this list); the dense LBA solver in
// dense_lm_solver.h; the marginalization of the leaving keyframe in marginalizer.cc (its Schur
// complement, Marginalize(), in slam/marginalization.h).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "common/camera.h"
#include "common/options.h"
#include "common/pose.h"
#include "runtime/basis_depth.h"
#include "slam/factors.h"
#include "slam/point_factors.h"

namespace ceres {
class Problem;
}

namespace bbc {

struct Keyframe {
  // Unique; need not increase with insertion order.
  int64_t id = 0;
  Pose T_cam_world;
  // The network's bases and confidence for this keyframe; not owned. Must stay valid while
  // the keyframe is in the window; without `marginalize` (batch GBA solves every keyframe)
  // for the optimizer's life. A keyframe marginalized out of the window is not read again.
  const BasisDepth* basis_depth = nullptr;
  // Of the size of the bases.
  PinholeCamera camera;
  // Initial basis weights (size N), e.g. a single-frame fit (FitWeightsToPoints).
  Eigen::VectorXd weights;
  // Pixels of this keyframe that get relative depth factors, chosen by the caller (pixel
  // selection, docs/design.md, "The SLAM maths").
  std::vector<Eigen::Vector2d> samples;
};

struct MapPoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // (keyframe id, observed pixel); observations of unknown keyframes are ignored.
  std::vector<std::pair<int64_t, Eigen::Vector2d>> observations;
  // The RGB-D sensor's depth (metres) at each observation, in the same order (0: none; empty:
  // none at all). GBA with points gives each a SensorDepthFactor (sensor_depth_sigma).
  std::vector<double> depths;
};

struct OptimizerOptions {
  // Keyframes in the sliding window of LBA (and of GBA with marginalization).
  int window = 8;
  // Standard deviations: relative and sparse depth residuals (metres), reprojection (pixels).
  double relative_sigma = 0.05;
  double sparse_sigma = 0.05;
  double reprojection_sigma_px = 1.0;
  // Information (1/σ²) of the prior r = √info (ŵ − w) on every solved weight block.
  double prior_information = 1.0;
  // "huber", "cauchy" or "none", on the whitened relative and sparse depth residuals.
  std::string robust_loss = "huber";
  // Scale of the robust loss, in units of sigma.
  double huber_delta = 2.0;
  // Pixels whose confidence is below this give no factor (0: every pixel).
  double min_confidence = 0.0;
  // LBA's relative depth factors (poses constant) take pixels of this confidence, in i and in j
  // (negative: min_confidence), and rows with residuals up to lba_relative_gate (negative:
  // relative_gate). Where the network is unsure its views disagree most, which is the room LBA
  // can take (docs/design.md, "The bases' room"); GBA, the marginalization and a host's problem,
  // which move poses, keep min_confidence and relative_gate, so that those depths do not pull
  // the trajectory.
  double lba_min_confidence = -1.0;
  double lba_relative_gate = -1.0;
  double LbaMinConfidence() const { return lba_min_confidence < 0 ? min_confidence : lba_min_confidence; }
  double LbaRelativeGate() const { return lba_relative_gate < 0 ? relative_gate : lba_relative_gate; }
  // After GBA, the window's weights solved again as LBA solves them (lba_min_confidence,
  // lba_relative_gate) with GBA's poses held: GBA keeps its rows confident so that the
  // network's unsure depths do not pull the poses, and this pass gives the weights back the
  // room LBA's rows take (docs/design.md, "The bases' room").
  bool gba_weight_pass = false;
  // The lower of the two confidence thresholds: the samples a keyframe keeps.
  double SampleMinConfidence() const { return std::min(min_confidence, LbaMinConfidence()); }
  // A relative factor whose depth residual at the current estimate exceeds this (metres) is
  // not created: occlusions and depth edges (0: keep all). Decided anew at every solve.
  double relative_gate = 0.3;
  // A relative factor's point whose bilinear cell in j spans a depth edge (corner depths
  // differing by more than this ratio) gives no residual at that step (DepthFactorOptions;
  // 0: no test). Without it, samples that land on occlusion boundaries pull the poses even
  // with exact bases (measured: docs/design.md, "SLAM side").
  double max_cell_depth_ratio = 1.05;
  // Least share of i's samples landing inside j with positive depth for the pair (i, j) to
  // get relative factors; estimated from at most `overlap_probes` evenly spread samples.
  double min_overlap = 0.2;
  int overlap_probes = 64;
  // Relative factors from each keyframe i go to its `max_neighbours` most overlapping solved
  // keyframes only (0: to every overlapping one).
  int max_neighbours = 0;
  // Standard deviation (metres) of GBA's scale anchor (0: none, the default): the distances
  // from the first solved keyframe of `scale_anchor_keyframes` others, spread evenly and
  // ending with the last, stay as they were before the solve. Each anchored keyframe keeps
  // its radial pose error (GBA's APE rises with the anchor in slam/optimizer_test.cc:
  // docs/design.md, "SLAM side"), and the anchor is not marginalized; the map points' priors
  // hold the scale instead. For GBA without map points (none observed).
  double scale_anchor_sigma = 0.0;
  int scale_anchor_keyframes = 2;
  // Standard deviation (metres) of the prior that keeps each map point near the position it
  // was given by SetMapPoints (the front end's metric triangulation; 0: none). Without it the
  // points follow the depth maps along their rays and the scene can shrink (see
  // ScaleAnchorFactor). A point's prior is a factor like any other: marginalized with the
  // point when the point leaves with the keyframes that observed it.
  double point_prior_sigma = 0.05;
  // σ (metres) at 1 m of a map point's depth in a keyframe against the sensor depth at its
  // observation (MapPoint::depths; σ grows with depth², a structured-light sensor's axial
  // noise; 0: no such factor). In GBA with points and in the marginalization, beside the
  // reprojection factor of the same view.
  double sensor_depth_sigma = 0.0;
  // Iterations per solve (Ceres's, or the dense LBA solver's), and Ceres's thread count.
  int max_iterations = 10;
  int num_threads = 1;
  // A solve stops when a step lowers the cost by less than this share of it (Ceres's
  // function_tolerance; the dense LBA solver uses it the same way).
  double function_tolerance = 1e-6;
  // LBA's solver: "dense" (the dense Levenberg–Marquardt of the file comment, one thread) or
  // "ceres". GBA always uses Ceres.
  std::string lba_solver = "dense";
  // Marginalize keyframes leaving the window (see the file comment); else drop them.
  bool marginalize = true;
  // Most map points the marginal prior keeps (those the leaving keyframe observed that the
  // window still observes, most observed first; 0: none, map points held constant when a
  // keyframe is marginalized). Each costs 3 dense columns of the prior; points past the cap
  // are held constant (new ones) or marginalized with the keyframe (ones the prior kept).
  int max_prior_points = 48;
  // Every field under its own name (configs/slam.yaml, section slam.optimizer).
  void Visit(OptionsVisitor& v);
  // Returns "" when valid, else e.g. "window = 1: must be >= 2".
  std::string Validate() const;
};

struct SolveSummary {
  // The Ceres cost ½ Σ ρ(|r|²) before and after (the dense LBA solver reports the same cost).
  double initial_cost = 0.0, final_cost = 0.0;
  // Steps tried, successful and unsuccessful.
  int iterations = 0;
  double seconds = 0.0;
  // Ceres's termination ("CONVERGENCE", "NO_CONVERGENCE", …; the dense solver uses the same
  // words), or "nothing to do" / the reason a solve was not run.
  std::string termination;
  // Residual blocks (the relative factors of a keyframe pair are one block) and rows.
  int residual_blocks = 0;
  int residuals = 0;
  // False when the solve failed or could not be set up; the estimate is then unchanged.
  bool ok = false;
  std::string message;
};

class DepthWeightOptimizer {
 public:
  // Throws bbc::Error with "DepthWeightOptimizer: " and Validate()'s message when the options are invalid.
  explicit DepthWeightOptimizer(const OptimizerOptions& options);
  ~DepthWeightOptimizer();
  DepthWeightOptimizer(const DepthWeightOptimizer&) = delete;
  DepthWeightOptimizer& operator=(const DepthWeightOptimizer&) = delete;

  // Appends a keyframe to the window, marginalizing (or dropping) the oldest when the window
  // overflows. Throws bbc::Error on a duplicate id, a missing BasisDepth, a camera or weight
  // size that does not match the bases, or non-finite weights.
  void AddKeyframe(const Keyframe& keyframe);
  // Map points (replacing any earlier ones); GBA with points refines their positions. Points
  // are known by their index: the marginal prior may refer to points that the marginalized
  // keyframes observed, so a later call must keep every earlier point at its index (it may
  // move points, change their observations and append new ones); a call with fewer points
  // than the prior refers to throws bbc::Error.
  void SetMapPoints(std::vector<MapPoint> points);

  // The single-frame least-squares fit of one keyframe's weights to the depths z(T X) of the
  // map points it observes (the starting point of LBA). ok = false, weights unchanged, when
  // fewer usable points than bases.
  SolveSummary FitWeightsToPoints(int64_t keyframe_id, const WeightFitOptions& fit_options = {});

  SolveSummary LocalBundleAdjust();
  SolveSummary GlobalBundleAdjust(bool with_points);

  // A keyframe's pose as a host's own optimization (or front end) left it; the next solve
  // starts from it. Throws bbc::Error for an unknown id or a non-finite pose.
  void SetPose(int64_t id, const Pose& T_cam_world);
  // A correction of the estimate from outside the window's factors (a loop closure): the
  // listed keyframes take their poses and the listed map points (by index) their positions
  // (and those as their priors), and the marginal prior moves with them, so that it does not
  // pull them back: first into the world the correction puts the window in (the transform S
  // of its oldest corrected keyframe, T_new = T_old · S⁻¹, applied to the prior's x₀ and J₀
  // exactly, to the prior's own first order), then block by block for what S leaves,
  // x₀ ← x_new ⊞ (x₀ ⊟ x_old) (pose_manifold.h's ⊟: t₀ + t_new − t_old, q₀ q_old⁻¹ q_new),
  // exact at the estimate (docs/design.md, "The plug-in"). Points past the known ones are
  // ignored. Throws bbc::Error for an unknown keyframe or a non-finite value.
  void Correct(const std::map<int64_t, Pose>& poses, const std::map<int, Eigen::Vector3d>& points);
  // Removes a keyframe (a host culled it): its factors are gone from later solves; when it is
  // in the window and the marginal prior holds its blocks, they are marginalized out of the
  // prior (the Schur complement of the prior's own Gaussian), so the information the prior
  // carries about the other blocks stays. The oldest keyframe left holds the gauge (GBA
  // without marginalization fixes its pose). Throws bbc::Error for an unknown id.
  void RemoveKeyframe(int64_t id);

  // The host's bundle adjustment (the paper's joint optimization in a host SLAM; docs/design.md,
  // "The plug-in"): the host's parameter blocks for the window's poses and the map points.
  struct HostBlocks {
    // Keyframe `id`'s pose block in pose_manifold.h's layout ([t, q] of T_cam_world, with
    // PoseManifold or an equivalent quaternion manifold set by the host), or nullptr: the
    // optimizer's own copy, added constant.
    std::function<double*(int64_t id)> pose;
    // Map point `index`'s position block (3 doubles, world; SetMapPoints' order), or nullptr:
    // the optimizer's own copy, added constant.
    std::function<double*(int index)> point;
    // Set: the host's pose blocks are [t, q] of T_world_body (its body's pose, a visual-
    // inertial host's), the camera at T_body_cam on the body; the factors see the camera
    // pose (T_world_body · T_body_cam)⁻¹ through BodyPoseCost (slam/body_pose.h).
    std::optional<Pose> T_body_cam;
    // False: the marginal prior is left out (loose coupling; a host that marginalizes its own
    // keyframes would count the reprojection information the prior holds twice).
    bool marginal_prior = true;
  };
  // Adds the window's depth-weight factors to the host's `problem`: the relative depth
  // factors of every overlapping pair, a sparse depth factor per map-point observation (the
  // host keeps its own reprojection factors), the prior on each weight block and the marginal
  // prior, the robust loss applied inside the factors (per row, as the dense LBA does), so the
  // problem's loss ownership does not matter. The weight blocks are the optimizer's own: they
  // are solved in place and must not outlive the next AddKeyframe or SetMapPoints. The factors
  // are linearized where the host's blocks are now (they are read first). Returns the residual
  // blocks added (0: nothing to add).
  int AddFactorsToProblem(ceres::Problem* problem, const HostBlocks& host);
  // After the host's solve: its pose and point blocks read back as the current estimate.
  void ReadHostBlocks(const HostBlocks& host);

  // Keyframes in insertion order, with their current estimates.
  std::vector<Keyframe> keyframes() const;
  const Keyframe& keyframe(int64_t id) const;
  std::vector<int64_t> window_ids() const;
  const std::vector<MapPoint>& map_points() const { return points_; }
  // The current marginal prior (absent before a keyframe was marginalized or when its rank was 0).
  const std::optional<MarginalPrior>& marginal_prior() const { return prior_; }
  // Keyframes marginalized so far.
  int num_marginalized() const { return num_marginalized_; }
  const OptimizerOptions& options() const { return options_; }

 private:
  struct State;
  // A block of the marginal prior: a keyframe's pose or weights, or (point ≥ 0) the position
  // of points_[point].
  struct PriorBlockRef {
    int64_t keyframe_id = 0;
    bool pose = false;
    int point = -1;
  };
  enum class Mode { kLocal, kGlobal, kGlobalWithPoints };

  SolveSummary Solve(Mode mode);
  void MarginalizeOldest();
  State& Find(int64_t id);
  // The data of one marginal-prior block.
  double* PriorBlockData(const PriorBlockRef& ref);
  const State& Find(int64_t id) const;
  bool PoseFixed(const State& s) const;

  OptimizerOptions options_;
  std::vector<std::unique_ptr<State>> keyframes_;
  std::map<int64_t, State*> by_id_;
  // Index into keyframes_ of the oldest window keyframe.
  size_t window_begin_ = 0;
  std::vector<MapPoint> points_;
  // The positions given to SetMapPoints: the points' priors (point_prior_sigma).
  std::vector<Eigen::Vector3d> point_priors_;
  // Points marginalized so far (their priors are in the marginal prior).
  std::set<int> marginalized_points_;
  std::optional<MarginalPrior> prior_;
  std::vector<PriorBlockRef> prior_refs_;
  int num_marginalized_ = 0;
};

}  // namespace bbc
