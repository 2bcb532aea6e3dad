// The depth-weight optimizer (docs/design.md, "The SLAM maths") on a rendered multi-view scene of one
// synthetic room whose bases are the exact depth with a per-keyframe low-frequency error:
// LBA beats the single-frame fit, the dense and the Ceres LBA solvers reach the same minimum,
// GBA lowers the pose error, marginalization changes the
// result by under 5 %, the marginal prior is well-formed, degenerate inputs give clean
// statuses and finite values, and the reprojection factor's Jacobians match numeric ones.

#include "slam/optimizer.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/check.h"
#include "common/pose.h"
#include "runtime/basis_depth.h"
#include "slam/pose_manifold.h"
#include "synth/gt_bases.h"
#include "synth/render.h"
#include "synth/scene.h"
#include "tests/support/jacobians.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

constexpr int kWidth = 80, kHeight = 60;
constexpr double kPi = 3.14159265358979323846;

PinholeCamera MakeCamera() { return PinholeCamera(62.0, 62.0, 39.5, 29.5, kWidth, kHeight); }


// One rendered view: exact depth and bases D_gt · [1 + e_k, x̄, ȳ, x̄ȳ] (x̄, ȳ ∈ [−½, ½)) with
// a low-frequency relative error e_k of 8 % that differs per keyframe and is not in the span
// of the others, so the best fit is imperfect; confidence 0 where nothing was hit.
struct View {
  Pose T_cam_world_gt;
  cv::Mat depth_gt;
  std::unique_ptr<BasisDepth> basis_depth;
};

struct World {
  synth::Scene scene;
  PinholeCamera camera = MakeCamera();
  std::vector<View> views;
};

// Cameras on a sideways line (with a small vertical wave), `step` metres apart, all looking
// at one point across the room, so that the views overlap and differ in rotation.
World MakeWorld(int num_views, double error_amplitude = 0.08, double step = 0.12) {
  World world;
  world.scene = synth::GenerateScene(7);
  const Eigen::Vector3d size = world.scene.room_size;
  const Eigen::Vector3d start(0.25 * size.x(), 0.2 * size.y(), 1.3), target(0.65 * size.x(), 0.8 * size.y(), 0.9);
  const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(target - start).normalized();
  for (int k = 0; k < num_views; ++k) {
    View view;
    const Eigen::Vector3d position = start + step * k * across + 0.08 * std::sin(1.3 * k) * Eigen::Vector3d::UnitZ();
    view.T_cam_world_gt = Pose::LookAt(position, target);
    view.depth_gt = synth::Render(world.scene, world.camera, view.T_cam_world_gt).depth;
    auto bd = std::make_unique<BasisDepth>();
    bd->bases = synth::GroundTruthBases(view.depth_gt, error_amplitude, 0.9 * k, 1.7 * k + 0.5);
    bd->confidence = cv::Mat(view.depth_gt > 0) / 255;
    bd->confidence.convertTo(bd->confidence, CV_32FC1);
    view.basis_depth = std::move(bd);
    world.views.push_back(std::move(view));
  }
  return world;
}

// Whether the depth around (u, v) is smooth: hit, and within 3 % over the 5×5 neighbourhood
// (what a pixel selection off depth edges gives).
bool Smooth(const cv::Mat& depth, int u, int v) {
  const float centre = depth.at<float>(v, u);
  if (!(centre > 0)) return false;
  for (int dv = -2; dv <= 2; ++dv)
    for (int du = -2; du <= 2; ++du) {
      const int x = std::clamp(u + du, 0, kWidth - 1), y = std::clamp(v + dv, 0, kHeight - 1);
      if (!(std::abs(depth.at<float>(y, x) - centre) <= 0.03f * centre)) return false;
    }
  return true;
}

// Every third pixel where the depth is smooth.
std::vector<Eigen::Vector2d> GridSamples(const cv::Mat& depth) {
  std::vector<Eigen::Vector2d> samples;
  for (int v = 1; v < kHeight - 1; v += 3)
    for (int u = 1; u < kWidth - 1; u += 3)
      if (Smooth(depth, u, v)) samples.emplace_back(u, v);
  return samples;
}

double GtDepth(const View& view, const Eigen::Vector2d& uv) {
  const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
  if (u < 0 || v < 0 || u >= kWidth || v >= kHeight) return 0.0;
  return view.depth_gt.at<float>(v, u);
}

// `per_view` points from random valid pixels of each view, their positions moved by
// N(0, position_noise); observed by the own view only, or by every view that sees the true
// point unoccluded (pixel = the true projection + N(0, pixel_noise)).
std::vector<MapPoint> MakePoints(const World& world, int per_view, double position_noise, bool all_views,
                                 double pixel_noise, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform_u(2, kWidth - 3), uniform_v(2, kHeight - 3);
  std::vector<MapPoint> points;
  for (size_t k = 0; k < world.views.size(); ++k) {
    const View& view = world.views[k];
    for (int n = 0; n < per_view;) {
      const Eigen::Vector2d uv(std::round(uniform_u(rng)), std::round(uniform_v(rng)));
      const double depth = GtDepth(view, uv);
      if (!(depth > 0.3) || !Smooth(view.depth_gt, static_cast<int>(uv.x()), static_cast<int>(uv.y()))) continue;
      ++n;
      const Eigen::Vector3d point_true = view.T_cam_world_gt.Inverse() * world.camera.Unproject(uv, depth);
      MapPoint point;
      point.position = point_true + position_noise * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      for (size_t j = 0; j < world.views.size(); ++j) {
        if (!all_views && j != k) continue;
        const Eigen::Vector3d in_j = world.views[j].T_cam_world_gt * point_true;
        if (in_j.z() < 0.1) continue;
        const Eigen::Vector2d pixel = world.camera.Project(in_j);
        if (!world.camera.Contains(pixel) || std::abs(GtDepth(world.views[j], pixel) - in_j.z()) > 0.03 * in_j.z()) continue;
        const Eigen::Vector2d noise = j == k ? Eigen::Vector2d::Zero() : Eigen::Vector2d(normal(rng), normal(rng));
        point.observations.emplace_back(static_cast<int64_t>(j), pixel + pixel_noise * noise);
      }
      points.push_back(point);
    }
  }
  return points;
}

// RMS of D(w) − D_gt over the hit pixels of every keyframe.
double DepthRmse(const World& world, const DepthWeightOptimizer& optimizer) {
  double sum = 0;
  int count = 0;
  for (const Keyframe& kf : optimizer.keyframes()) {
    const View& view = world.views[kf.id];
    const cv::Mat depth = kf.basis_depth->Depth(kf.weights);
    for (int v = 0; v < kHeight; ++v)
      for (int u = 0; u < kWidth; ++u) {
        const float gt = view.depth_gt.at<float>(v, u);
        if (!(gt > 0)) continue;
        const double e = depth.at<float>(v, u) - gt;
        sum += e * e;
        ++count;
      }
  }
  return std::sqrt(sum / count);
}

// RMS camera-centre error, no alignment (the first pose is at ground truth).
double Ape(const World& world, const DepthWeightOptimizer& optimizer) {
  double sum = 0;
  int count = 0;
  for (const Keyframe& kf : optimizer.keyframes()) {
    const Eigen::Vector3d c = kf.T_cam_world.Inverse().translation();
    const Eigen::Vector3d c_gt = world.views[kf.id].T_cam_world_gt.Inverse().translation();
    sum += (c - c_gt).squaredNorm();
    ++count;
  }
  return std::sqrt(sum / count);
}

Pose Perturb(const Pose& T, std::mt19937_64& rng, double angle, double translation) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
  const Pose delta(Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis)),
                   translation * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized());
  return delta * T;
}

Keyframe MakeKeyframe(const World& world, int k, const Pose& T_cam_world) {
  Keyframe kf;
  kf.id = k;
  kf.T_cam_world = T_cam_world;
  kf.basis_depth = world.views[k].basis_depth.get();
  kf.camera = world.camera;
  kf.weights = Eigen::Vector4d(1, 0, 0, 0);
  kf.samples = GridSamples(world.views[k].depth_gt);
  return kf;
}

OptimizerOptions TestOptions(int window, bool marginalize) {
  OptimizerOptions options;
  options.window = window;
  options.marginalize = marginalize;
  options.min_confidence = 0.5;
  options.relative_sigma = 0.3;
  options.sparse_sigma = 0.05;
  options.reprojection_sigma_px = 0.5;
  options.max_iterations = 20;
  return options;
}

// Adds the keyframes one by one, each fitted to its own points, then LBA.
void RunIncrementalLba(const World& world, DepthWeightOptimizer* optimizer, bool lba) {
  for (size_t k = 0; k < world.views.size(); ++k) {
    optimizer->AddKeyframe(MakeKeyframe(world, static_cast<int>(k), world.views[k].T_cam_world_gt));
    ASSERT_TRUE(optimizer->FitWeightsToPoints(static_cast<int64_t>(k)).ok);
    if (lba) {
      const SolveSummary s = optimizer->LocalBundleAdjust();
      ASSERT_TRUE(s.ok) << s.message;
      EXPECT_LE(s.final_cost, s.initial_cost + 1e-9);
    }
  }
}

OptimizerOptions WithLbaSolver(OptimizerOptions options, const std::string& lba_solver) {
  options.lba_solver = lba_solver;
  return options;
}

TEST(DepthWeightOptimizer, LbaBeatsTheSingleFrameFit) {
  const World world = MakeWorld(8);
  // A few noisy points per keyframe, as a sparse sensor gives.
  const std::vector<MapPoint> points = MakePoints(world, 6, 0.05, false, 0.0, 1);
  for (const std::string solver : {"dense", "ceres"}) {
    SCOPED_TRACE(solver);
    DepthWeightOptimizer single(TestOptions(8, true)), lba(WithLbaSolver(TestOptions(8, true), solver));
    single.SetMapPoints(points);
    lba.SetMapPoints(points);
    RunIncrementalLba(world, &single, false);
    RunIncrementalLba(world, &lba, true);
    const SolveSummary last = lba.LocalBundleAdjust();
    ASSERT_TRUE(last.ok) << last.message;
    EXPECT_GT(last.residuals, 1000);
    const double rmse_single = DepthRmse(world, single), rmse_lba = DepthRmse(world, lba);
    std::printf("depth RMSE: single-frame fit %.4f m, LBA (%s) %.4f m\n", rmse_single, solver.c_str(), rmse_lba);
    EXPECT_LT(rmse_lba, 0.8 * rmse_single);
  }
}

// The multi-view room (docs/design.md, "The bases' room"), with the shipped factor weights
// and LBA rows (configs/slam.yaml).
OptimizerOptions ShippedOptions() {
  OptimizerOptions options = TestOptions(8, true);
  options.prior_information = 1.0;
  options.huber_delta = 2.0;
  options.max_neighbours = 2;
  options.max_iterations = 10;
  options.lba_min_confidence = 0.0;
  options.lba_relative_gate = 1.0;
  return options;
}

// The largest change of any keyframe's weights from `start` (by keyframe id).
double LargestWeightChange(const DepthWeightOptimizer& optimizer, const std::map<int64_t, Eigen::VectorXd>& start) {
  double change = 0;
  for (const auto& [id, w] : start) change = std::max(change, (optimizer.keyframe(id).weights - w).lpNorm<Eigen::Infinity>());
  return change;
}

// Exact bases (the true depth lies in their span); two overlapping keyframes whose weights
// carry opposite in-span errors (depth × 1.06 and × 0.94) disagree wherever they overlap,
// and LBA must remove most of the error.
TEST(DepthWeightOptimizer, LbaRemovesOppositeInSpanErrorsOfTwoViews) {
  const World world = MakeWorld(2, 0.0);
  DepthWeightOptimizer optimizer(ShippedOptions());
  const std::map<int64_t, Eigen::VectorXd> start = {{0, Eigen::Vector4d(1.06, 0, 0, 0)}, {1, Eigen::Vector4d(0.94, 0, 0, 0)}};
  for (const auto& [id, w] : start) {
    Keyframe kf = MakeKeyframe(world, static_cast<int>(id), world.views[id].T_cam_world_gt);
    kf.weights = w;
    optimizer.AddKeyframe(kf);
  }
  const double before = DepthRmse(world, optimizer);
  const SolveSummary s = optimizer.LocalBundleAdjust();
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_GT(s.residuals, 200);
  const double after = DepthRmse(world, optimizer), change = LargestWeightChange(optimizer, start);
  std::printf("opposite in-span errors: depth RMSE %.4f -> %.4f m, largest weight change %.4f\n", before, after, change);
  EXPECT_LT(after, 0.3 * before);
  EXPECT_GT(change, 0.04);
}

// A shared error: both keyframes' bases are [D, D' − D, x̄D, ȳD], D the true depth and D' the
// depth of the same room with its walls 0.25 m further along x, and both start at weights
// (1, 1, 0, 0) — the wrong room, which both views see alike. The truth (1, 0, 0, 0) is in
// the span, but no disagreement between the views points at it: LBA must leave the weights.
TEST(DepthWeightOptimizer, LbaLeavesAnInSpanErrorBothViewsShare) {
  World world = MakeWorld(2, 0.0);
  synth::Scene moved = world.scene;
  ASSERT_EQ(moved.shapes[0].kind, synth::ShapeKind::kRoom);
  moved.shapes[0].T_world_shape.translation().x() += 0.25;
  DepthWeightOptimizer optimizer(ShippedOptions());
  std::map<int64_t, Eigen::VectorXd> start;
  for (int k = 0; k < 2; ++k) {
    View& view = world.views[k];
    const cv::Mat wrong = synth::Render(moved, world.camera, view.T_cam_world_gt).depth;
    std::vector<cv::Mat>& bases = view.basis_depth->bases;
    bases[1] = wrong - view.depth_gt;
    bases[1].setTo(0, (wrong <= 0) | (view.depth_gt <= 0));
    Keyframe kf = MakeKeyframe(world, k, view.T_cam_world_gt);
    kf.weights = start[k] = Eigen::Vector4d(1, 1, 0, 0);
    optimizer.AddKeyframe(kf);
  }
  const double before = DepthRmse(world, optimizer);
  ASSERT_GT(before, 0.05);  // the moved walls are in view
  const SolveSummary s = optimizer.LocalBundleAdjust();
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_GT(s.residuals, 200);
  const double change = LargestWeightChange(optimizer, start);
  std::printf("shared in-span error: depth RMSE %.4f -> %.4f m, largest weight change %.4f\n", before,
              DepthRmse(world, optimizer), change);
  EXPECT_LT(change, 0.02);
}

// The dense LBA solver and Ceres get the same problem (the same factors, rows and initial
// cost) and reach the same minimum: one LBA over a full window of single-frame fits.
TEST(DepthWeightOptimizer, DenseAndCeresLbaReachTheSameMinimum) {
  const World world = MakeWorld(8);
  const std::vector<MapPoint> points = MakePoints(world, 6, 0.05, false, 0.0, 1);
  std::vector<std::unique_ptr<DepthWeightOptimizer>> optimizers;
  std::vector<SolveSummary> summaries;
  for (const std::string solver : {"dense", "ceres"}) {
    OptimizerOptions options = WithLbaSolver(TestOptions(8, true), solver);
    options.max_iterations = 100;
    options.function_tolerance = 1e-14;  // to the minimum, not Ceres's default 1e-6 short of it
    optimizers.push_back(std::make_unique<DepthWeightOptimizer>(options));
    optimizers.back()->SetMapPoints(points);
    RunIncrementalLba(world, optimizers.back().get(), false);
    summaries.push_back(optimizers.back()->LocalBundleAdjust());
    ASSERT_TRUE(summaries.back().ok) << solver << ": " << summaries.back().message;
    EXPECT_EQ(summaries.back().termination, "CONVERGENCE") << solver;
    std::printf("LBA %s: cost %.9g -> %.9g, %d iterations, %.1f ms\n", solver.c_str(), summaries.back().initial_cost,
                summaries.back().final_cost, summaries.back().iterations, 1e3 * summaries.back().seconds);
  }
  const SolveSummary &dense = summaries[0], &ceres = summaries[1];
  EXPECT_EQ(dense.residual_blocks, ceres.residual_blocks);
  EXPECT_EQ(dense.residuals, ceres.residuals);
  EXPECT_NEAR(dense.initial_cost, ceres.initial_cost, 1e-12 * ceres.initial_cost);
  EXPECT_LT(dense.final_cost, 0.5 * dense.initial_cost);
  EXPECT_NEAR(dense.final_cost, ceres.final_cost, 1e-6 * ceres.final_cost);
  for (const Keyframe& kf : optimizers[0]->keyframes()) {
    const Eigen::VectorXd& w_ceres = optimizers[1]->keyframe(kf.id).weights;
    EXPECT_LT((kf.weights - w_ceres).lpNorm<Eigen::Infinity>(), 1e-5) << "keyframe " << kf.id << ": dense "
                                                                      << kf.weights.transpose() << ", ceres " << w_ceres.transpose();
  }
  EXPECT_NEAR(DepthRmse(world, *optimizers[0]), DepthRmse(world, *optimizers[1]), 1e-6);
}

// The same with a sliding window of 4 and marginalization (the marginal prior in the problem),
// LBA after every keyframe: the estimates stay together over the whole sequence.
TEST(DepthWeightOptimizer, DenseAndCeresLbaAgreeWithTheMarginalPrior) {
  const World world = MakeWorld(10);
  const std::vector<MapPoint> points = MakePoints(world, 6, 0.02, true, 0.3, 5);
  std::vector<std::unique_ptr<DepthWeightOptimizer>> optimizers;
  for (const std::string solver : {"dense", "ceres"}) {
    OptimizerOptions options = WithLbaSolver(TestOptions(4, true), solver);
    options.max_iterations = 100;
    options.function_tolerance = 1e-14;  // to the minimum, not Ceres's default 1e-6 short of it
    optimizers.push_back(std::make_unique<DepthWeightOptimizer>(options));
    optimizers.back()->SetMapPoints(points);
    RunIncrementalLba(world, optimizers.back().get(), true);
    ASSERT_TRUE(optimizers.back()->marginal_prior().has_value());
  }
  double max_difference = 0;
  for (const Keyframe& kf : optimizers[0]->keyframes()) {
    max_difference = std::max(max_difference, (kf.weights - optimizers[1]->keyframe(kf.id).weights).lpNorm<Eigen::Infinity>());
  }
  const double rmse_dense = DepthRmse(world, *optimizers[0]), rmse_ceres = DepthRmse(world, *optimizers[1]);
  std::printf("LBA with marginalization: RMSE dense %.6f m, ceres %.6f m, weights differ by %.2g\n", rmse_dense, rmse_ceres,
              max_difference);
  EXPECT_LT(max_difference, 1e-5);
  EXPECT_NEAR(rmse_dense, rmse_ceres, 1e-6);
}

TEST(DepthWeightOptimizer, GbaLowersThePoseError) {
  // Pose refinement needs bases consistent to a few per cent: the relative factors of
  // inconsistent bases pull the poses (a bias, not noise).
  const World world = MakeWorld(8, 0.02);
  std::vector<MapPoint> points = MakePoints(world, 8, 0.02, true, 0.3, 2);
  DepthWeightOptimizer optimizer(TestOptions(8, true));
  optimizer.SetMapPoints(points);
  std::mt19937_64 rng(3);
  for (int k = 0; k < 8; ++k) {
    const Pose T = k == 0 ? world.views[k].T_cam_world_gt : Perturb(world.views[k].T_cam_world_gt, rng, 0.02, 0.08);
    optimizer.AddKeyframe(MakeKeyframe(world, k, T));
    ASSERT_TRUE(optimizer.FitWeightsToPoints(k).ok);
  }
  const double ape_before = Ape(world, optimizer), rmse_before = DepthRmse(world, optimizer);
  const SolveSummary s = optimizer.GlobalBundleAdjust(true);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_LT(s.final_cost, s.initial_cost);
  const double ape_after = Ape(world, optimizer), rmse_after = DepthRmse(world, optimizer);
  std::printf("APE %.4f -> %.4f m, depth RMSE %.4f -> %.4f m (%d iterations, %.3f s)\n", ape_before, ape_after, rmse_before,
              rmse_after, s.iterations, s.seconds);
  EXPECT_LT(ape_after, 0.6 * ape_before);
  EXPECT_LT(rmse_after, rmse_before);
  EXPECT_TRUE(optimizer.keyframe(0).T_cam_world.IsApprox(world.views[0].T_cam_world_gt, 1e-9));
}

// LBA's rows (lba_min_confidence, lba_relative_gate) reach only LBA and the weight pass: with
// the left half of every keyframe unsure (C 0.3), GBA's poses are the same whatever LBA
// takes; LBA itself has more rows; and gba_weight_pass is exactly GBA, then LBA.
TEST(DepthWeightOptimizer, LbaRowsReachOnlyLbaAndTheWeightPass) {
  World world = MakeWorld(6, 0.02);
  for (View& view : world.views) view.basis_depth->confidence.colRange(0, kWidth / 2) *= 0.3;
  const std::vector<MapPoint> points = MakePoints(world, 8, 0.02, true, 0.3, 2);
  const auto run = [&](double lba_min_confidence, bool pass, bool lba_after) {
    OptimizerOptions options = TestOptions(6, true);
    options.lba_min_confidence = lba_min_confidence;
    options.gba_weight_pass = pass;
    auto optimizer = std::make_unique<DepthWeightOptimizer>(options);
    optimizer->SetMapPoints(points);
    std::mt19937_64 rng(3);
    for (int k = 0; k < 6; ++k) {
      const Pose T = k == 0 ? world.views[k].T_cam_world_gt : Perturb(world.views[k].T_cam_world_gt, rng, 0.01, 0.04);
      optimizer->AddKeyframe(MakeKeyframe(world, k, T));
      EXPECT_TRUE(optimizer->FitWeightsToPoints(k).ok);
    }
    EXPECT_TRUE(optimizer->GlobalBundleAdjust(true).ok);
    if (lba_after) EXPECT_TRUE(optimizer->LocalBundleAdjust().ok);
    return optimizer;
  };
  const auto strict = run(-1, false, false), relaxed = run(0.0, false, false);
  for (int k = 0; k < 6; ++k) {
    EXPECT_TRUE(strict->keyframe(k).T_cam_world.IsApprox(relaxed->keyframe(k).T_cam_world, 1e-9)) << "keyframe " << k;
    EXPECT_LT((strict->keyframe(k).weights - relaxed->keyframe(k).weights).norm(), 1e-9) << "keyframe " << k;
  }
  const auto passed = run(0.0, true, false), then_lba = run(0.0, false, true);
  for (int k = 0; k < 6; ++k) {
    EXPECT_TRUE(passed->keyframe(k).T_cam_world.IsApprox(then_lba->keyframe(k).T_cam_world, 1e-12)) << "keyframe " << k;
    EXPECT_LT((passed->keyframe(k).weights - then_lba->keyframe(k).weights).norm(), 1e-12) << "keyframe " << k;
    EXPECT_GT((passed->keyframe(k).weights - relaxed->keyframe(k).weights).norm(), 1e-6) << "keyframe " << k;
  }
  EXPECT_GT(relaxed->LocalBundleAdjust().residuals, strict->LocalBundleAdjust().residuals);
}

// The point priors sit where SetMapPoints put the points, for every solve: a second GBA from
// the first one's result starts at the first one's final cost. (A prior re-anchored at the
// pre-solve positions would start the second solve with those residuals at zero, lower.)
// No relative samples and negligible weight priors, so that nothing else is re-decided.
TEST(DepthWeightOptimizer, PointPriorsStayAtTheGivenPositions) {
  const World world = MakeWorld(6, 0.02);
  OptimizerOptions options = TestOptions(6, true);
  options.prior_information = 1e-12;
  options.max_iterations = 100;
  options.function_tolerance = 1e-14;
  DepthWeightOptimizer optimizer(options);
  optimizer.SetMapPoints(MakePoints(world, 8, 0.05, true, 0.3, 2));
  std::mt19937_64 rng(3);
  for (int k = 0; k < 6; ++k) {
    Keyframe kf = MakeKeyframe(world, k, k == 0 ? world.views[k].T_cam_world_gt : Perturb(world.views[k].T_cam_world_gt, rng, 0.02, 0.08));
    kf.samples.clear();
    optimizer.AddKeyframe(kf);
    ASSERT_TRUE(optimizer.FitWeightsToPoints(k).ok);
  }
  const SolveSummary first = optimizer.GlobalBundleAdjust(true);
  ASSERT_TRUE(first.ok) << first.message;
  // The point priors' cost at the first result: what a re-anchored prior would drop.
  const std::vector<MapPoint> given = MakePoints(world, 8, 0.05, true, 0.3, 2);
  double prior_cost = 0;
  for (size_t k = 0; k < given.size(); ++k) {
    prior_cost += 0.5 * (optimizer.map_points()[k].position - given[k].position).squaredNorm() / std::pow(options.point_prior_sigma, 2);
  }
  const SolveSummary second = optimizer.GlobalBundleAdjust(true);
  ASSERT_TRUE(second.ok) << second.message;
  std::printf("first GBA cost %.3f -> %.3f (point priors %.3f of it); second from %.3f\n", first.initial_cost, first.final_cost,
              prior_cost, second.initial_cost);
  // The second solve may take in an observation or two that now projects inside an image
  // (a few tenths here); a re-anchored prior would start it lower by all of prior_cost.
  EXPECT_GT(prior_cost, 5.0);
  EXPECT_LT(std::abs(second.initial_cost - first.final_cost), 0.1 * prior_cost);
  EXPECT_LE(second.final_cost, second.initial_cost + 1e-9);
}

// Keyframes added one by one (new ones with poses perturbed by 8 cm / 1.1° when `with_gba`),
// each fitted to its points, then GBA (with points, when asked) and LBA; window 4, so 6 of 10
// leave it.
struct IncrementalResult {
  double rmse = 0, ape = 0, ape_before = 0;
};

IncrementalResult RunIncremental(const World& world, const std::vector<MapPoint>& points, bool marginalize, bool with_gba,
                                 uint64_t seed = 4) {
  DepthWeightOptimizer optimizer(TestOptions(4, marginalize));
  optimizer.SetMapPoints(points);
  std::mt19937_64 rng(seed);
  double before = 0;
  for (size_t k = 0; k < world.views.size(); ++k) {
    const int id = static_cast<int>(k);
    const Pose& T_gt = world.views[k].T_cam_world_gt;
    const Pose T = k == 0 || !with_gba ? T_gt : Perturb(T_gt, rng, 0.02, 0.08);
    before += (T.Inverse().translation() - T_gt.Inverse().translation()).squaredNorm();
    optimizer.AddKeyframe(MakeKeyframe(world, id, T));
    EXPECT_TRUE(optimizer.FitWeightsToPoints(id).ok);
    if (with_gba) {
      const SolveSummary gba = optimizer.GlobalBundleAdjust(true);
      EXPECT_TRUE(gba.ok) << gba.message;
    }
    const SolveSummary lba = optimizer.LocalBundleAdjust();
    EXPECT_TRUE(lba.ok) << lba.message;
  }
  EXPECT_EQ(optimizer.num_marginalized(), marginalize ? static_cast<int>(world.views.size()) - 4 : 0);
  EXPECT_TRUE(optimizer.marginal_prior().has_value() == marginalize);
  return {DepthRmse(world, optimizer), Ape(world, optimizer), std::sqrt(before / world.views.size())};
}

TEST(DepthWeightOptimizer, MarginalizationChangesTheLbaResultByUnderFivePercent) {
  const World world = MakeWorld(10);
  const std::vector<MapPoint> points = MakePoints(world, 6, 0.02, true, 0.3, 5);
  const IncrementalResult on = RunIncremental(world, points, true, false);
  const IncrementalResult off = RunIncremental(world, points, false, false);
  std::printf("LBA, marginalization on: RMSE %.4f m; off (keyframes dropped): %.4f m\n", on.rmse, off.rmse);
  EXPECT_LE(std::abs(on.rmse - off.rmse), 0.05 * off.rmse);
}

// The sliding-window GBA (marginalization on: window 4, the marginal prior standing in for
// the keyframes that left, including the map points they observed) against the full batch
// GBA over every keyframe after every insertion, over 8 draws of the pose perturbations and
// the points: the final depth RMSE and APE (every keyframe) are within 5 % of the batch's
// on average, and both lower the APE. Single draws differ by up to ±30 % either way (the
// estimate's own noise at 80×60 with 6 points per view); the mean is what the test holds.
TEST(DepthWeightOptimizer, SlidingWindowGbaStaysWithinFivePercentOfTheBatchGba) {
  const World world = MakeWorld(10, 0.02);
  double rmse_on = 0, rmse_off = 0, ape_on = 0, ape_off = 0, ape_before = 0;
  constexpr int kDraws = 8;
  for (int draw = 1; draw <= kDraws; ++draw) {
    const std::vector<MapPoint> points = MakePoints(world, 6, 0.02, true, 0.3, 10 + draw);
    const IncrementalResult on = RunIncremental(world, points, true, true, draw);
    const IncrementalResult off = RunIncremental(world, points, false, true, draw);
    std::printf("draw %d: APE before %.4f m; marginalized RMSE %.4f m, APE %.4f m; batch RMSE %.4f m, APE %.4f m\n", draw,
                on.ape_before, on.rmse, on.ape, off.rmse, off.ape);
    rmse_on += on.rmse / kDraws;
    rmse_off += off.rmse / kDraws;
    ape_on += on.ape / kDraws;
    ape_off += off.ape / kDraws;
    ape_before += on.ape_before / kDraws;
  }
  std::printf("mean: APE before %.4f m; marginalized RMSE %.4f m, APE %.4f m; batch RMSE %.4f m, APE %.4f m\n", ape_before, rmse_on,
              ape_on, rmse_off, ape_off);
  EXPECT_LE(std::abs(rmse_on - rmse_off), 0.05 * rmse_off);
  EXPECT_LE(std::abs(ape_on - ape_off), 0.05 * ape_off);
  EXPECT_LT(ape_on, 0.75 * ape_before);
  EXPECT_LT(ape_off, 0.75 * ape_before);
}

// RMS camera-centre error over the given keyframes.
double Ape(const World& world, const DepthWeightOptimizer& optimizer, const std::vector<int64_t>& ids) {
  double sum = 0;
  for (int64_t id : ids) {
    const Eigen::Vector3d c = optimizer.keyframe(id).T_cam_world.Inverse().translation();
    sum += (c - world.views[id].T_cam_world_gt.Inverse().translation()).squaredNorm();
  }
  return std::sqrt(sum / ids.size());
}

// What marginalization promises: the marginal prior carries the information of the keyframes
// that left, so one GBA over the window with the prior gives the window's keyframes what the
// batch GBA over all keyframes gives them. Both start from the same perturbed poses (the
// prior is linearized there); what still differs: the prior's fixed linearization point, its
// cap on map points, and the relative factors between keyframes that were never in one
// window, which the batch forms and the sliding window never does. A GBA
// over the window's keyframes alone (no prior: the old keyframes' information dropped, the
// window's first pose fixed where it was) shows what the prior is worth.
TEST(DepthWeightOptimizer, MarginalizedGbaMatchesTheBatchOnTheWindow) {
  const World world = MakeWorld(10, 0.02);
  const std::vector<MapPoint> points = MakePoints(world, 6, 0.02, true, 0.3, 5);
  double marginalized_sum = 0, batch_sum = 0, alone_sum = 0, before_sum = 0;
  for (int seed = 0; seed < 4; ++seed) {
    std::vector<Pose> poses;
    std::mt19937_64 rng(40 + seed);
    for (size_t k = 0; k < world.views.size(); ++k) {
      poses.push_back(k == 0 ? world.views[k].T_cam_world_gt : Perturb(world.views[k].T_cam_world_gt, rng, 0.02, 0.08));
    }
    // Keyframes `first` … 9 added (each fitted to its points), then one GBA with points.
    const auto run = [&](bool marginalize, int first) {
      auto optimizer = std::make_unique<DepthWeightOptimizer>(TestOptions(4, marginalize));
      optimizer->SetMapPoints(points);
      for (int k = first; k < static_cast<int>(world.views.size()); ++k) {
        optimizer->AddKeyframe(MakeKeyframe(world, k, poses[k]));
        EXPECT_TRUE(optimizer->FitWeightsToPoints(k).ok);
      }
      const SolveSummary s = optimizer->GlobalBundleAdjust(true);
      EXPECT_TRUE(s.ok) << s.message;
      return optimizer;
    };
    const auto marginalized = run(true, 0), batch = run(false, 0), alone = run(false, 6);
    const std::vector<int64_t> window = marginalized->window_ids();
    ASSERT_EQ(window, (std::vector<int64_t>{6, 7, 8, 9}));
    double before = 0;
    for (int64_t id : window) {
      before += (poses[id].Inverse().translation() - world.views[id].T_cam_world_gt.Inverse().translation()).squaredNorm();
    }
    before = std::sqrt(before / window.size());
    const double m = Ape(world, *marginalized, window), b = Ape(world, *batch, window), a = Ape(world, *alone, window);
    std::printf("seed %d: window APE before %.4f m; marginalized %.4f m, batch %.4f m, window alone %.4f m\n", seed, before, m, b, a);
    marginalized_sum += m;
    batch_sum += b;
    alone_sum += a;
    before_sum += before;
  }
  std::printf("mean window APE: before %.4f m; marginalized %.4f m, batch %.4f m, window alone %.4f m\n", before_sum / 4,
              marginalized_sum / 4, batch_sum / 4, alone_sum / 4);
  // No worse than the batch by more than 5 % (it comes out 34 % better here; the likeliest
  // reason, not proven: the batch also forms relative factors between keyframes that were
  // never in one window, and the bases' 2 % structured errors make those pull the poses), and
  // clearly better than dropping the old keyframes.
  EXPECT_LE(marginalized_sum, 1.05 * batch_sum);
  EXPECT_LT(marginalized_sum, 0.8 * alone_sum);
  EXPECT_LT(marginalized_sum, 0.75 * before_sum);
}

TEST(DepthWeightOptimizer, MarginalPriorCoversTheWindow) {
  const World world = MakeWorld(6);
  DepthWeightOptimizer optimizer(TestOptions(4, true));
  const std::vector<MapPoint> points = MakePoints(world, 6, 0.0, true, 0.0, 6);
  optimizer.SetMapPoints(points);
  for (int k = 0; k < 6; ++k) optimizer.AddKeyframe(MakeKeyframe(world, k, world.views[k].T_cam_world_gt));
  EXPECT_EQ(optimizer.num_marginalized(), 2);
  EXPECT_EQ(optimizer.window_ids(), (std::vector<int64_t>{2, 3, 4, 5}));
  ASSERT_TRUE(optimizer.marginal_prior().has_value());
  const MarginalPrior& prior = *optimizer.marginal_prior();
  // Poses (6) and weights (4) of the window's four keyframes (keyframe 5 was added before
  // keyframe 1 left), and the points that keyframes 0 and 1 observed and the window still
  // observes (3 each).
  int poses = 0, weights = 0, point_blocks = 0;
  for (const PriorBlock& block : prior.blocks) {
    poses += block.kind == PriorBlock::Kind::kPose;
    weights += block.kind == PriorBlock::Kind::kEuclidean && block.ambient_size() == 4;
    point_blocks += block.kind == PriorBlock::Kind::kEuclidean && block.ambient_size() == 3;
  }
  int shared_points = 0;
  for (const MapPoint& p : points) {
    bool left = false, window = false;
    for (const auto& observation : p.observations) (observation.first < 2 ? left : window) = true;
    shared_points += left && window;
  }
  EXPECT_EQ(poses, 4);
  EXPECT_EQ(weights, 4);
  EXPECT_GT(point_blocks, 0);
  EXPECT_LE(point_blocks, shared_points);
  EXPECT_EQ(prior.tangent_size(), 4 * (kPoseTangentSize + 4) + 3 * point_blocks);
  // The prior knows points by their index: a point list that drops them is refused, one that
  // keeps them (and adds more) is taken.
  EXPECT_TRUE(ThrowsErrorWith(
      [&] { optimizer.SetMapPoints({}); },
      "SetMapPoints: 0 points, but the marginal prior refers to point 35 (keep earlier points at their indices)"));
  std::vector<MapPoint> more = points;
  more.push_back(points.front());
  EXPECT_NO_THROW(optimizer.SetMapPoints(more));
  // max_prior_points = 0: the points are held constant, the prior is on the window alone.
  OptimizerOptions no_points = TestOptions(4, true);
  no_points.max_prior_points = 0;
  DepthWeightOptimizer without(no_points);
  without.SetMapPoints(points);
  for (int k = 0; k < 6; ++k) without.AddKeyframe(MakeKeyframe(world, k, world.views[k].T_cam_world_gt));
  ASSERT_TRUE(without.marginal_prior().has_value());
  EXPECT_EQ(without.marginal_prior()->tangent_size(), 4 * (kPoseTangentSize + 4));
  EXPECT_NO_THROW(without.SetMapPoints({}));
  EXPECT_GT(prior.J0.rows(), 0);
  EXPECT_TRUE(prior.J0.allFinite() && prior.r0.allFinite());
  // Linearized at the current estimate, which is a minimum of nothing yet: r₀ is finite and
  // the prior's Hessian is positive semi-definite by construction.
  const Eigen::MatrixXd H = prior.J0.transpose() * prior.J0;
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(H).eigenvalues().minCoeff(), -1e-6);
  const SolveSummary s = optimizer.GlobalBundleAdjust(false);
  EXPECT_TRUE(s.ok) << s.message;
}

// A loop closure's correction moves the window and its points by one world transform S
// (T_cam_world · S⁻¹, S X). Correct moves the marginal prior with them, so that GBA's solution
// moves with them too (to second order in how far the window is from the prior's
// linearization point: docs/design.md, "The plug-in"); moving the estimate alone leaves the
// prior pulling it back.
TEST(DepthWeightOptimizer, CorrectMovesTheMarginalPriorWithTheWindow) {
  const World world = MakeWorld(8, 0.02);
  const std::vector<MapPoint> points = MakePoints(world, 6, 0.02, true, 0.3, 5);
  std::vector<Pose> poses;
  std::mt19937_64 rng(41);
  for (size_t k = 0; k < world.views.size(); ++k) {
    poses.push_back(k == 0 ? world.views[k].T_cam_world_gt : Perturb(world.views[k].T_cam_world_gt, rng, 0.01, 0.03));
  }
  const Pose S(Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, 1, 0.2).normalized())), Eigen::Vector3d(0.2, -0.1, 0.15));
  const auto run = [&](int how) {  // 0: as is, 1: corrected, 2: moved without the prior
    OptimizerOptions options = TestOptions(4, true);
    options.function_tolerance = 1e-12;  // both converged: the comparison is of minima
    auto optimizer = std::make_unique<DepthWeightOptimizer>(options);
    optimizer->SetMapPoints(points);
    for (int k = 0; k < static_cast<int>(world.views.size()); ++k) {
      optimizer->AddKeyframe(MakeKeyframe(world, k, poses[k]));
      EXPECT_TRUE(optimizer->FitWeightsToPoints(k).ok);
    }
    EXPECT_TRUE(optimizer->marginal_prior().has_value());
    if (how > 0) {
      std::map<int64_t, Pose> moved;
      for (int64_t id : optimizer->window_ids()) moved[id] = optimizer->keyframe(id).T_cam_world * S.Inverse();
      std::map<int, Eigen::Vector3d> moved_points;
      std::vector<MapPoint> shifted = optimizer->map_points();
      for (size_t i = 0; i < shifted.size(); ++i) {
        shifted[i].position = S * shifted[i].position;
        moved_points[static_cast<int>(i)] = shifted[i].position;
      }
      if (how == 1) {
        optimizer->Correct(moved, moved_points);
      } else {
        for (const auto& [id, T] : moved) optimizer->SetPose(id, T);
        optimizer->SetMapPoints(shifted);
      }
    }
    const SolveSummary s = optimizer->GlobalBundleAdjust(true);
    EXPECT_TRUE(s.ok) << s.message;
    return optimizer;
  };
  const auto plain = run(0), corrected = run(1), moved = run(2);
  double corrected_error = 0, moved_error = 0;
  for (int64_t id : plain->window_ids()) {
    // Where the uncorrected solution lands, seen in the corrected world: camera centres S c.
    const Eigen::Vector3d expected = S * plain->keyframe(id).T_cam_world.Inverse().translation();
    corrected_error = std::max(corrected_error, (corrected->keyframe(id).T_cam_world.Inverse().translation() - expected).norm());
    moved_error = std::max(moved_error, (moved->keyframe(id).T_cam_world.Inverse().translation() - expected).norm());
    EXPECT_LT((corrected->keyframe(id).weights - plain->keyframe(id).weights).norm(), 0.05 * plain->keyframe(id).weights.norm());
  }
  std::printf("GBA after a world transform of the window: camera centres off the transformed solution by %.5f m with "
              "Correct, %.5f m moving the estimate alone\n",
              corrected_error, moved_error);
  EXPECT_LT(corrected_error, 1e-3);
  EXPECT_LT(corrected_error, 0.2 * moved_error);
  EXPECT_TRUE(ThrowsErrorWith([&] { plain->Correct({{77, Pose()}}, {}); }, "no keyframe 77"));
}

// RemoveKeyframe of a window keyframe the prior holds: its blocks are marginalized out of the
// prior (the Schur complement of the prior's own information), the others keep theirs; GBA
// still runs, and the keyframe is gone from the window and the solves.
TEST(DepthWeightOptimizer, RemoveKeyframeMarginalizesItOutOfThePrior) {
  const World world = MakeWorld(6);
  DepthWeightOptimizer optimizer(TestOptions(4, true));
  optimizer.SetMapPoints(MakePoints(world, 6, 0.0, true, 0.0, 6));
  for (int k = 0; k < 6; ++k) {  // each fitted to its points: weights that tell the keyframes apart
    optimizer.AddKeyframe(MakeKeyframe(world, k, world.views[k].T_cam_world_gt));
    ASSERT_TRUE(optimizer.FitWeightsToPoints(k).ok);
  }
  ASSERT_TRUE(optimizer.marginal_prior().has_value());
  const MarginalPrior before = *optimizer.marginal_prior();
  // The blocks of keyframe 3 in the prior: its pose and weights, known by their values x₀.
  const Keyframe& removed = optimizer.keyframe(3);
  double pose[kPoseSize];
  PoseToBlock(removed.T_cam_world, pose);
  std::vector<int> removed_columns, kept_columns;
  std::vector<const PriorBlock*> kept_blocks;
  for (size_t j = 0, column = 0; j < before.blocks.size(); ++j) {
    const PriorBlock& b = before.blocks[j];
    const bool is_pose = b.kind == PriorBlock::Kind::kPose && (b.x0 - Eigen::Map<const Eigen::VectorXd>(pose, kPoseSize)).norm() < 1e-12;
    const bool is_weights = b.kind == PriorBlock::Kind::kEuclidean && b.ambient_size() == 4 && (b.x0 - removed.weights).norm() < 1e-12;
    for (int c = 0; c < b.tangent_size(); ++c) (is_pose || is_weights ? removed_columns : kept_columns).push_back(static_cast<int>(column) + c);
    if (!is_pose && !is_weights) kept_blocks.push_back(&b);
    column += static_cast<size_t>(b.tangent_size());
  }
  ASSERT_EQ(removed_columns.size(), static_cast<size_t>(kPoseTangentSize + 4));
  optimizer.RemoveKeyframe(3);
  EXPECT_EQ(optimizer.window_ids(), (std::vector<int64_t>{2, 4, 5}));
  ASSERT_TRUE(optimizer.marginal_prior().has_value());
  const MarginalPrior& after = *optimizer.marginal_prior();
  ASSERT_EQ(after.blocks.size(), kept_blocks.size());
  for (size_t j = 0; j < kept_blocks.size(); ++j) EXPECT_LT((after.blocks[j].x0 - kept_blocks[j]->x0).norm(), 1e-12);
  // Its information is the Schur complement of the old one's.
  const Eigen::MatrixXd H = before.J0.transpose() * before.J0;
  const auto take = [&](const std::vector<int>& rows, const std::vector<int>& cols) {
    Eigen::MatrixXd out(rows.size(), cols.size());
    for (size_t i = 0; i < rows.size(); ++i) {
      for (size_t j = 0; j < cols.size(); ++j) out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = H(rows[i], cols[j]);
    }
    return out;
  };
  const Eigen::MatrixXd H_mm = take(removed_columns, removed_columns), H_km = take(kept_columns, removed_columns);
  const Eigen::MatrixXd schur = take(kept_columns, kept_columns) - H_km * H_mm.completeOrthogonalDecomposition().pseudoInverse() * H_km.transpose();
  const Eigen::MatrixXd H_after = after.J0.transpose() * after.J0;
  EXPECT_LT((H_after - schur).norm(), 1e-6 * std::max(1.0, schur.norm())) << (H_after - schur).norm();
  EXPECT_TRUE(optimizer.GlobalBundleAdjust(true).ok);
  EXPECT_TRUE(ThrowsErrorWith([&] { optimizer.keyframe(3); }, "no keyframe 3"));
  // A keyframe that left the window is removed without touching the prior.
  const Eigen::MatrixXd J_after = after.J0;
  optimizer.RemoveKeyframe(0);
  EXPECT_EQ(optimizer.marginal_prior()->J0, J_after);
  EXPECT_EQ(optimizer.keyframes().size(), 4u);
}

// ---- degenerate cases ----

bool AllFinite(const DepthWeightOptimizer& optimizer) {
  for (const Keyframe& kf : optimizer.keyframes()) {
    if (!kf.weights.allFinite() || !kf.T_cam_world.IsFinite())
      return false;
  }
  for (const MapPoint& p : optimizer.map_points()) {
    if (!p.position.allFinite()) return false;
  }
  return true;
}

TEST(DepthWeightOptimizerDegenerate, NoKeyframeNoOverlapNoPointIsNothingToDo) {
  DepthWeightOptimizer optimizer(TestOptions(4, true));
  SolveSummary s = optimizer.LocalBundleAdjust();
  EXPECT_TRUE(s.ok);
  EXPECT_EQ(s.termination, "nothing to do");
  s = optimizer.GlobalBundleAdjust(true);
  EXPECT_TRUE(s.ok);
  // Two keyframes looking away from each other.
  const World world = MakeWorld(2);
  Keyframe a = MakeKeyframe(world, 0, world.views[0].T_cam_world_gt);
  Keyframe b = MakeKeyframe(world, 1, Pose(Eigen::Quaterniond(Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitY())), Eigen::Vector3d::Zero()) *
                                          world.views[0].T_cam_world_gt);
  optimizer.AddKeyframe(a);
  optimizer.AddKeyframe(b);
  for (bool local : {true, false}) {
    s = local ? optimizer.LocalBundleAdjust() : optimizer.GlobalBundleAdjust(true);
    EXPECT_TRUE(s.ok) << s.message;
    EXPECT_EQ(s.termination, "nothing to do") << s.message;
    EXPECT_FALSE(s.message.empty());
  }
  EXPECT_TRUE(optimizer.keyframe(1).weights.isApprox(b.weights));
  EXPECT_TRUE(AllFinite(optimizer));
}

TEST(DepthWeightOptimizerDegenerate, EveryPixelBelowTheConfidenceThreshold) {
  const World world = MakeWorld(3);
  OptimizerOptions options = TestOptions(4, true);
  options.min_confidence = 2.0;  // the confidence is at most 1
  DepthWeightOptimizer optimizer(options);
  optimizer.SetMapPoints(MakePoints(world, 6, 0.0, true, 0.0, 7));
  for (int k = 0; k < 3; ++k) optimizer.AddKeyframe(MakeKeyframe(world, k, world.views[k].T_cam_world_gt));
  for (int mode = 0; mode < 3; ++mode) {
    const SolveSummary s = mode == 0 ? optimizer.LocalBundleAdjust() : optimizer.GlobalBundleAdjust(mode == 2);
    EXPECT_TRUE(s.ok) << s.message;
    if (mode < 2) {
      EXPECT_EQ(s.termination, "nothing to do");  // reprojection factors remain with points
    }
  }
  EXPECT_TRUE(AllFinite(optimizer));
  WeightFitOptions fit;
  fit.min_confidence = 2.0;
  const SolveSummary s = optimizer.FitWeightsToPoints(0, fit);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("usable points"), std::string::npos) << s.message;
}

TEST(DepthWeightOptimizerDegenerate, FewerPointsThanBases) {
  const World world = MakeWorld(1);
  DepthWeightOptimizer optimizer(TestOptions(4, true));
  std::vector<MapPoint> points = MakePoints(world, 3, 0.0, false, 0.0, 8);
  optimizer.SetMapPoints(points);
  optimizer.AddKeyframe(MakeKeyframe(world, 0, world.views[0].T_cam_world_gt));
  const SolveSummary s = optimizer.FitWeightsToPoints(0);
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.message, "3 usable points for 4 bases in keyframe 0");
  EXPECT_TRUE(optimizer.keyframe(0).weights.isApprox(Eigen::Vector4d(1, 0, 0, 0)));
  // The sparse factors alone (3 points, 4 weights) leave the weights to the prior: finite.
  const SolveSummary lba = optimizer.LocalBundleAdjust();
  EXPECT_TRUE(lba.ok) << lba.message;
  EXPECT_TRUE(AllFinite(optimizer));
}

TEST(DepthWeightOptimizerDegenerate, PointBehindTheCamera) {
  const World world = MakeWorld(3);
  std::vector<MapPoint> points = MakePoints(world, 6, 0.0, true, 0.0, 9);
  MapPoint behind;
  behind.position = world.views[0].T_cam_world_gt.Inverse() * Eigen::Vector3d(0.1, 0.1, -1.0);
  behind.observations = {{0, Eigen::Vector2d(40, 30)}, {1, Eigen::Vector2d(41, 30)}};
  points.push_back(behind);
  DepthWeightOptimizer optimizer(TestOptions(4, true));
  optimizer.SetMapPoints(points);
  for (int k = 0; k < 3; ++k) {
    optimizer.AddKeyframe(MakeKeyframe(world, k, world.views[k].T_cam_world_gt));
    ASSERT_TRUE(optimizer.FitWeightsToPoints(k).ok);
  }
  for (int mode = 0; mode < 3; ++mode) {
    const SolveSummary s = mode == 0 ? optimizer.LocalBundleAdjust() : optimizer.GlobalBundleAdjust(mode == 2);
    EXPECT_TRUE(s.ok) << s.message;
    EXPECT_TRUE(std::isfinite(s.final_cost));
  }
  EXPECT_TRUE(AllFinite(optimizer));
}

TEST(DepthWeightOptimizerDegenerate, BadOptionsAndKeyframesThrow) {
  OptimizerOptions options;
  EXPECT_EQ(options.Validate(), "");
  options.window = 1;
  EXPECT_EQ(options.Validate(), "window = 1: must be in [2, 64]");
  EXPECT_TRUE(
      ThrowsErrorWith([&] { DepthWeightOptimizer{options}; }, "DepthWeightOptimizer: window = 1: must be in [2, 64]"));
  options = OptimizerOptions();
  options.robust_loss = "tukey";
  EXPECT_NE(options.Validate().find("robust_loss"), std::string::npos);
  options = OptimizerOptions();
  options.relative_sigma = 0;
  EXPECT_EQ(options.Validate(), "relative_sigma = 0: must be in [1e-06, 1000]");
  options = OptimizerOptions();
  EXPECT_EQ(options.lba_solver, "dense");
  options.lba_solver = "sparse";
  EXPECT_EQ(options.Validate(), "lba_solver = 'sparse': must be one of dense, ceres");
  options.lba_solver = "ceres";
  EXPECT_EQ(options.Validate(), "");
  options = OptimizerOptions();
  options.max_cell_depth_ratio = 0.5;
  EXPECT_EQ(options.Validate(), "max_cell_depth_ratio = 0.5: must be 0 or in [1, 100]");
  options.max_cell_depth_ratio = 0;
  EXPECT_EQ(options.Validate(), "");
  options.max_prior_points = -1;
  EXPECT_EQ(options.Validate(), "max_prior_points = -1: must be in [0, 1000]");
  const World world = MakeWorld(1);
  DepthWeightOptimizer optimizer{OptimizerOptions()};
  Keyframe kf = MakeKeyframe(world, 0, world.views[0].T_cam_world_gt);
  kf.weights = Eigen::Vector3d(1, 0, 0);
  EXPECT_TRUE(ThrowsErrorWith([&] { optimizer.AddKeyframe(kf); }, "AddKeyframe: keyframe 0 weights"));
  kf = MakeKeyframe(world, 0, world.views[0].T_cam_world_gt);
  optimizer.AddKeyframe(kf);
  EXPECT_TRUE(
      ThrowsErrorWith([&] { optimizer.AddKeyframe(kf); }, "AddKeyframe: duplicate keyframe id 0"));  // duplicate id
  EXPECT_TRUE(ThrowsErrorWith([&] { optimizer.keyframe(5); }, "DepthWeightOptimizer: no keyframe 5"));
}

// ---- ReprojectionFactor ----

TEST(ReprojectionFactor, JacobiansMatchNumericAndBehindIsZero) {
  const PinholeCamera camera = MakeCamera();
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Pose T(Eigen::Quaterniond(Eigen::AngleAxisd(uniform(rng), Eigen::Vector3d(uniform(rng), uniform(rng), 1).normalized())),
                 Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)));
    Eigen::Matrix<double, kPoseSize, 1> pose;
    PoseToBlock(T, pose.data());
    if (trial % 2) pose.tail<4>() *= 1.2;  // off the unit sphere too
    Eigen::Vector3d point = T.Inverse() * Eigen::Vector3d(uniform(rng), uniform(rng), 2.0 + uniform(rng));
    const ReprojectionFactor factor(camera, Eigen::Vector2d(40 + 5 * uniform(rng), 30 + 5 * uniform(rng)), 0.7);
    Eigen::Vector2d r;
    Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor> J_pose;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_point;
    const double* params[] = {pose.data(), point.data()};
    double* jacobians[] = {J_pose.data(), J_point.data()};
    ASSERT_TRUE(factor.Evaluate(params, r.data(), jacobians));
    testing_support::ExpectJacobiansMatchNumeric(factor, {pose, point}, {}, "reprojection trial " + std::to_string(trial), 1e-5);
  }
  // Behind the camera: zeros, finite.
  Eigen::Matrix<double, kPoseSize, 1> pose;
  PoseToBlock(Pose::Identity(), pose.data());
  const Eigen::Vector3d point(0.2, 0.1, -1.0);
  const ReprojectionFactor factor(camera, Eigen::Vector2d(40, 30), 1.0);
  Eigen::Vector2d r;
  Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor> J_pose;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> J_point;
  const double* params[] = {pose.data(), point.data()};
  double* jacobians[] = {J_pose.data(), J_point.data()};
  ASSERT_TRUE(factor.Evaluate(params, r.data(), jacobians));
  EXPECT_EQ(r.norm(), 0.0);
  EXPECT_EQ(J_pose.norm() + J_point.norm(), 0.0);
}

// ---- SensorDepthFactor ----

TEST(SensorDepthFactor, ResidualScalesWithDepthSquaredAndJacobiansMatchNumeric) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const Pose T(Eigen::Quaterniond(Eigen::AngleAxisd(uniform(rng), Eigen::Vector3d(uniform(rng), 1, uniform(rng)).normalized())),
                 Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)));
    Eigen::Matrix<double, kPoseSize, 1> pose;
    PoseToBlock(T, pose.data());
    if (trial % 2) pose.tail<4>() *= 0.9;  // off the unit sphere too
    const double z = 2.0 + uniform(rng);
    Eigen::Vector3d point = T.Inverse() * Eigen::Vector3d(uniform(rng), uniform(rng), z);
    const double measured = z + 0.01 * uniform(rng);
    const SensorDepthFactor factor(measured, 0.002);
    EXPECT_NEAR(factor.sigma(), 0.002 * measured * measured, 1e-15);
    if (trial % 2 == 0) {
      double r = 0;
      const double* params[] = {pose.data(), point.data()};
      ASSERT_TRUE(factor.Evaluate(params, &r, nullptr));
      EXPECT_NEAR(r, (z - measured) / factor.sigma(), 1e-9);
    }
    testing_support::ExpectJacobiansMatchNumeric(factor, {pose, point}, {}, "sensor depth trial " + std::to_string(trial), 1e-5);
  }
  // Behind the camera: zero residual and Jacobians.
  Eigen::Matrix<double, kPoseSize, 1> pose;
  PoseToBlock(Pose::Identity(), pose.data());
  const Eigen::Vector3d point(0.2, 0.1, -1.0);
  const SensorDepthFactor factor(2.0, 0.0015);
  double r = 1;
  Eigen::Matrix<double, 1, kPoseSize> J_pose;
  Eigen::Matrix<double, 1, 3> J_point;
  const double* params[] = {pose.data(), point.data()};
  double* jacobians[] = {J_pose.data(), J_point.data()};
  ASSERT_TRUE(factor.Evaluate(params, &r, jacobians));
  EXPECT_EQ(r, 0.0);
  EXPECT_EQ(J_pose.norm() + J_point.norm(), 0.0);
  EXPECT_TRUE(ThrowsErrorWith([] { SensorDepthFactor(0.0, 0.0015); }, "SensorDepthFactor: depth = 0"));
  OptimizerOptions bad;
  bad.sensor_depth_sigma = -1;
  EXPECT_NE(bad.Validate().find("sensor_depth_sigma = -1: must be in [0, 1]"), std::string::npos) << bad.Validate();
}

// ---- ScaleAnchorFactor, PointPriorFactor ----

TEST(ScaleAnchorFactor, JacobiansMatchNumeric) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const ScaleAnchorFactor factor({0.7, 1.3}, 0.01);
  ASSERT_EQ(factor.num_residuals(), 2);
  std::vector<Eigen::Matrix<double, kPoseSize, 1>> poses(3);
  for (auto& pose : poses) {
    PoseToBlock(Pose(Eigen::Quaterniond(Eigen::AngleAxisd(uniform(rng), Eigen::Vector3d(uniform(rng), 1, uniform(rng)).normalized())),
                     Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng))),
                pose.data());
  }
  poses[2].tail<4>() *= 1.1;  // off the unit sphere too
  const auto eval = [&](const std::vector<Eigen::Matrix<double, kPoseSize, 1>>& p, std::vector<Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor>>* J) {
    Eigen::Vector2d r;
    const double* params[] = {p[0].data(), p[1].data(), p[2].data()};
    if (J) {
      J->resize(3);
      double* jacobians[] = {(*J)[0].data(), (*J)[1].data(), (*J)[2].data()};
      EXPECT_TRUE(factor.Evaluate(params, r.data(), jacobians));
    } else {
      EXPECT_TRUE(factor.Evaluate(params, r.data(), nullptr));
    }
    return r;
  };
  std::vector<Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor>> J;
  const Eigen::Vector2d r = eval(poses, &J);
  const Eigen::Vector3d c0 = TransformToWorld(poses[0].data(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(r[0], ((TransformToWorld(poses[1].data(), Eigen::Vector3d::Zero()) - c0).norm() - 0.7) / 0.01, 1e-9);
  testing_support::ExpectJacobiansMatchNumeric(factor, {poses[0], poses[1], poses[2]}, {}, "scale anchor", 1e-5);
}

TEST(PointPriorFactor, ResidualAndJacobian) {
  const PointPriorFactor factor(Eigen::Vector3d(1, 2, 3), 0.5);
  const Eigen::Vector3d point(1.5, 2, 2);
  const double* params[] = {point.data()};
  Eigen::Vector3d r;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> J;
  double* jacobians[] = {J.data()};
  ASSERT_TRUE(factor.Evaluate(params, r.data(), jacobians));
  EXPECT_TRUE(r.isApprox(Eigen::Vector3d(1, 0, -2)));
  EXPECT_TRUE(J.isApprox(2 * Eigen::Matrix3d::Identity()));
}

}  // namespace
}  // namespace bbc
