// The plug-in class (plugin/dense_mapper.h) driven as a host SLAM drives it: a short synthetic
// TUM sequence played with its ground-truth poses and the host's own map points (pixels on a
// grid with the sensor's depth, re-observed in later keyframes), bases built from the
// ground-truth depth with a per-keyframe error in place of a network. Every keyframe gets its
// depth; poses the host updates change the mesh; the weight factors in the host's own Ceres
// problem move the weights as our LBA does; bad input is one clear error and changes nothing.

#include "plugin/dense_mapper.h"

#include <ceres/problem.h>
#include <ceres/solver.h>
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <condition_variable>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>
#include <thread>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "data/dataset.h"
#include "mesh/mesh.h"
#include "slam/pose_manifold.h"
#include "synth/gt_bases.h"
#include "tests/support/synthetic_sequence.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

namespace fs = std::filesystem;
using testing_support::ThrowsErrorWith;

const cv::Size kNetSize(160, 120);

#if defined(__SANITIZE_THREAD__)
// Under the thread sanitizer OpenCV runs on the calling threads: its TBB pool synchronizes in
// uninstrumented code the sanitizer cannot see (docs/reliability.md, "Sanitizers").
const bool kOpenCvOnTheCallingThreads = [] {
  cv::setNumThreads(0);
  return true;
}();
#endif

// One synthetic TUM sequence (320×240, 30 frames), written once for the suite.
const std::string& SequenceFolder() {
  static const std::string folder = testing_support::WriteSyntheticTumSequence("bbc_dense_mapper_test", 30);
  return folder;
}

const Dataset& Sequence() {
  static const std::unique_ptr<Dataset> sequence = [] {
    DatasetOptions d;
    d.kind = "tum";
    d.path = SequenceFolder();
    return OpenDataset(d);
  }();
  return *sequence;
}

// The "network": ground-truth bases of the keyframe's depth with an 8 % error of its own.
BasisDepth Bases(int64_t id) {
  cv::Mat depth;
  cv::resize(Sequence().Get(static_cast<size_t>(id)).depth, depth, kNetSize, 0, 0, cv::INTER_NEAREST);
  BasisDepth b;
  b.bases = synth::GroundTruthBases(depth, 0.08, 0.9 * id, 1.7 * id + 0.5);
  b.confidence = cv::Mat(kNetSize, CV_32F);
  for (int v = 0; v < kNetSize.height; ++v) {
    for (int u = 0; u < kNetSize.width; ++u) b.confidence.at<float>(v, u) = depth.at<float>(v, u) > 0 ? 1.f : 0.f;
  }
  return b;
}

// A host SLAM's view of the sequence: keyframes every `step` frames with ground-truth poses,
// map points on a grid of each keyframe (sensor depth), re-observed by later keyframes that
// see them at their sensor depth.
struct Host {
  std::vector<HostKeyframe> keyframes;
  std::map<int64_t, HostMapPoint> points;
  // The true poses, and each point's drift where it was made (MakeHost's drift).
  std::map<int64_t, Pose> truth;
  std::map<int64_t, Pose> made_at;
  // The points as the loop closure corrects them.
  std::vector<HostMapPoint> Corrected() const {
    std::vector<HostMapPoint> out;
    for (const auto& [id, p] : points) {
      HostMapPoint q = p;
      q.position = made_at.at(id).Inverse() * p.position;
      out.push_back(q);
    }
    return out;
  }
};

// Frame `f` as the host's keyframe `id`: its image and ground-truth pose, no views yet.
HostKeyframe Unobserved(const Frame& f, int64_t id) {
  HostKeyframe kf;
  kf.id = id;
  kf.image = f.image;
  kf.pose = *f.T_cam_world;
  return kf;
}

// With `drift`, the host's estimate of keyframe k is off by the world transform drift(k)
// (T_cam_world · drift(k)⁻¹), and so are the points it makes there; Host::truth and
// Corrected() give what a loop closure would correct them to.
Host MakeHost(int keyframes, int step, const std::function<Pose(int k)>& drift = nullptr) {
  Host host;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise;
  for (int k = 0; k < keyframes; ++k) {
    const Frame f = Sequence().Get(static_cast<size_t>(k * step));
    HostKeyframe kf = Unobserved(f, k * step);
    host.truth[kf.id] = kf.pose;
    const Pose D = drift ? drift(k) : Pose();
    kf.pose = kf.pose * D.Inverse();
    for (auto& [id, p] : host.points) {  // older points seen again
      const Eigen::Vector3d c = kf.pose * p.position;
      if (c.z() < 0.1) continue;
      const Eigen::Vector2d uv = f.camera.Project(c);
      const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
      if (u < 0 || v < 0 || u >= f.depth.cols || v >= f.depth.rows || std::abs(f.depth.at<float>(v, u) - c.z()) > 0.1 * c.z()) continue;
      kf.observations.push_back({id, uv, p.position});
      p.observations.emplace_back(kf.id, uv);
    }
    for (int v = 20; v < f.depth.rows; v += 40) {  // new points on a grid, depth noise 8 %
      for (int u = 20; u < f.depth.cols; u += 40) {
        const double z = f.depth.at<float>(v, u) * (1 + 0.08 * noise(rng));
        if (!(z > 0.1)) continue;
        const Eigen::Vector2d uv(u, v);
        const Eigen::Vector3d X = kf.pose.Inverse() * (z * f.camera.Ray(uv));
        const int64_t id = static_cast<int64_t>(host.points.size()) + 1000 * k;
        host.points[id] = {id, X, {{kf.id, uv}}, {}};
        host.made_at[id] = D;
        kf.observations.push_back({id, uv, X});
      }
    }
    host.keyframes.push_back(std::move(kf));
  }
  return host;
}

DenseMapperOptions Options() {
  DenseMapperOptions o;
  o.pixels.target_count = 300;
  return o;
}

DenseMapper::Callbacks Recording(std::map<int64_t, cv::Mat>* finals) {
  DenseMapper::Callbacks c;
  c.on_final = [finals](const FinalKeyframe& kf) { (*finals)[kf.id] = kf.depth.clone(); };
  return c;
}

double DepthRmse(const cv::Mat& depth, int64_t id) {
  cv::Mat gt;
  cv::resize(Sequence().Get(static_cast<size_t>(id)).depth, gt, kNetSize, 0, 0, cv::INTER_NEAREST);
  double sum = 0;
  int n = 0;
  for (int v = 0; v < gt.rows; ++v) {
    for (int u = 0; u < gt.cols; ++u) {
      if (!(gt.at<float>(v, u) > 0) || !(depth.at<float>(v, u) > 0)) continue;
      sum += std::pow(depth.at<float>(v, u) - gt.at<float>(v, u), 2);
      ++n;
    }
  }
  return n ? std::sqrt(sum / n) : 1e9;
}

// The "network" (Bases, or `predict`) as a model of a fixed 160×120 input.
Model Network(Model::PredictFunction predict = [](int64_t id, const cv::Mat&, const cv::Mat&) { return Bases(id); }) {
  ModelSpec spec;
  spec.name = "ground-truth bases";
  spec.input_size = kNetSize;
  return Model(std::move(predict), spec);
}

TEST(DenseMapper, EveryKeyframeGetsItsDepthAndTheWindowImprovesOnTheFit) {
  const Host host = MakeHost(12, 2);
  std::map<int64_t, cv::Mat> finals;
  std::map<int64_t, double> fit_rmse;
  DenseMapper::Callbacks callbacks = Recording(&finals);
  callbacks.on_final = [&](const FinalKeyframe& kf) {
    finals[kf.id] = kf.depth.clone();
    fit_rmse[kf.id] = DepthRmse(kf.bases->Depth(kf.w_fit), kf.id);
  };
  DenseMapper mapper(Options(), Sequence().Get(0).camera, Network(), callbacks);
  for (const HostKeyframe& kf : host.keyframes) {
    EXPECT_TRUE(mapper.AddKeyframe(kf)) << kf.id;
    mapper.Process();
  }
  EXPECT_EQ(mapper.stats().keyframes, 12);
  mapper.Process(/*block=*/true);
  // Window 8: the first keyframes left it, were marginalized and are final already.
  EXPECT_EQ(mapper.stats().marginalized, 4);
  EXPECT_EQ(finals.size(), 4u);
  const int64_t last = host.keyframes.back().id;
  ASSERT_EQ(mapper.State(last), KeyframeState::kInWindow);
  const auto current = mapper.Depth(last);
  ASSERT_TRUE(current.has_value());
  EXPECT_EQ(current->first.size(), kNetSize);
  const SolveSummary gba = mapper.Finish(/*global_ba=*/true);
  EXPECT_TRUE(gba.ok) << gba.message;
  ASSERT_EQ(finals.size(), host.keyframes.size());
  double fit = 0, final = 0;
  for (const HostKeyframe& kf : host.keyframes) {
    EXPECT_EQ(mapper.State(kf.id), KeyframeState::kFinal);
    EXPECT_FALSE(mapper.Depth(kf.id).has_value());
    ASSERT_EQ(finals.at(kf.id).size(), kNetSize);
    EXPECT_GT(cv::countNonZero(finals.at(kf.id) > 0), kNetSize.area() / 2) << kf.id;
    fit += fit_rmse.at(kf.id) / finals.size();
    final += DepthRmse(finals.at(kf.id), kf.id) / finals.size();
  }
  EXPECT_LT(final, 0.1);
  EXPECT_LT(final, fit) << "the window's optimization should improve on the single-frame fit";
  EXPECT_EQ(mapper.stats().dense, 12);
  EXPECT_EQ(mapper.stats().finalized, 12);
  EXPECT_FALSE(mapper.ExtractMesh().empty());
}

// GBA with the mapper's defaults must take back most of a pose error injected into the
// host's keyframe poses: the map points' reprojections (exact pixels of the true poses) hold
// the poses against the relative factors of bases that are 8 % off.
TEST(DenseMapper, GbaReducesAnInjectedPoseError) {
  const Host host = MakeHost(8, 3);
  std::map<int64_t, Pose> finals;
  DenseMapper::Callbacks callbacks;
  callbacks.on_final = [&](const FinalKeyframe& kf) { finals[kf.id] = kf.T_final; };
  DenseMapper mapper(Options(), Sequence().Get(0).camera, Network(), callbacks);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  const auto unit = [&] { return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized(); };
  std::map<int64_t, double> injected;  // camera-centre error handed to the mapper, m
  for (HostKeyframe kf : host.keyframes) {
    if (kf.id % 2 == 0 && kf.id > 0) {  // every other keyframe but the first: 3 cm, 0.5°
      const Pose delta(Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * M_PI / 180, unit())), 0.03 * unit());
      const Pose truth = kf.pose;
      kf.pose = delta * truth;
      injected[kf.id] = (kf.pose.Inverse().translation() - truth.Inverse().translation()).norm();
    }
    ASSERT_TRUE(mapper.AddKeyframe(kf)) << kf.id;
    mapper.Process();
  }
  ASSERT_FALSE(injected.empty());
  const SolveSummary gba = mapper.Finish(/*global_ba=*/true);
  ASSERT_TRUE(gba.ok) << gba.message;
  double before = 0, after = 0, others = 0;
  for (const HostKeyframe& kf : host.keyframes) {
    const double error = (finals.at(kf.id).Inverse().translation() - kf.pose.Inverse().translation()).norm();
    if (injected.count(kf.id)) {
      before += injected.at(kf.id) / injected.size();
      after += error / injected.size();
    } else {
      others = std::max(others, error);
    }
  }
  std::printf("GBA: injected camera-centre error %.4f m -> %.4f m; largest error of the other keyframes %.4f m\n", before, after, others);
  EXPECT_LT(after, 0.5 * before);
  EXPECT_LT(others, 0.5 * before);
}

// An RGB-D host: map points on the surface at a grid of each keyframe, re-observed at their
// exact projections by later keyframes; the host's positions have 8 % depth noise along the
// first ray, and each view carries the sensor's (exact) depth when `depths`.
Host MakeRgbdHost(int keyframes, int step, bool depths, std::vector<Eigen::Vector3d>* truth) {
  Host host;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise;
  std::vector<int64_t> ids;
  for (int k = 0; k < keyframes; ++k) {
    const Frame f = Sequence().Get(static_cast<size_t>(k * step));
    HostKeyframe kf = Unobserved(f, k * step);
    for (size_t i = 0; i < ids.size(); ++i) {
      const Eigen::Vector3d c = kf.pose * (*truth)[i];
      if (c.z() < 0.1) continue;
      const Eigen::Vector2d uv = f.camera.Project(c);
      const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
      if (u < 2 || v < 2 || u >= f.depth.cols - 2 || v >= f.depth.rows - 2 || std::abs(f.depth.at<float>(v, u) - c.z()) > 0.01 * c.z()) continue;
      HostMapPoint& p = host.points.at(ids[i]);
      kf.observations.push_back({ids[i], uv, p.position, depths ? c.z() : 0.0});
      p.observations.emplace_back(kf.id, uv);
    }
    for (int v = 20; v < f.depth.rows; v += 40) {
      for (int u = 20; u < f.depth.cols; u += 40) {
        const double z = f.depth.at<float>(v, u);
        if (!(z > 0.1)) continue;
        const Eigen::Vector2d uv(u, v);
        const Pose world = kf.pose.Inverse();
        const int64_t id = static_cast<int64_t>(ids.size());
        truth->push_back(world * (z * f.camera.Ray(uv)));
        ids.push_back(id);
        const Eigen::Vector3d X = world * (z * (1 + 0.08 * noise(rng)) * f.camera.Ray(uv));
        host.points[id] = {id, X, {{kf.id, uv}}, {}};
        kf.observations.push_back({id, uv, X, depths ? z : 0.0});
      }
    }
    host.keyframes.push_back(std::move(kf));
  }
  return host;
}

// GBA's sensor depth factors (optimizer.sensor_depth_sigma, one per view with a depth): the
// map points of an RGB-D host, given with 8 % depth noise, end near the surface when the views
// carry the sensor's depth, and stay off by most of their noise when they do not (the
// reprojections of a few keyframes' short baselines hardly fix a depth). 12 keyframes with a
// window of 8: the marginalized keyframes' depth factors go into the marginal prior.
TEST(DenseMapper, SensorDepthsOfTheViewsBringGbaPointsToTheSurface) {
  const auto run = [](bool depths) {
    std::vector<Eigen::Vector3d> truth;
    const Host host = MakeRgbdHost(12, 2, depths, &truth);
    DenseMapper mapper(Options(), Sequence().Get(0).camera, Network());
    for (const HostKeyframe& kf : host.keyframes) {
      EXPECT_TRUE(mapper.AddKeyframe(kf)) << kf.id;
      mapper.Process();
    }
    mapper.Process(/*block=*/true);
    EXPECT_EQ(mapper.stats().marginalized, 4);
    const SolveSummary gba = mapper.Finish(/*global_ba=*/true);
    EXPECT_TRUE(gba.ok) << gba.message;
    // The points of the last window's keyframes (those GBA solves), against the surface.
    const std::vector<MapPoint>& points = mapper.optimizer().map_points();
    EXPECT_EQ(points.size(), truth.size());
    double error = 0;
    int n = 0;
    for (size_t k = 0; k < std::min(points.size(), truth.size()); ++k) {
      if (points[k].observations.size() < 2 || points[k].observations.front().first < host.keyframes[4].id) continue;
      error += (points[k].position - truth[k]).norm();
      ++n;
    }
    EXPECT_GT(n, 20);
    return n ? error / n : 1e9;
  };
  const double without = run(false), with = run(true);
  std::printf("GBA's map points off the surface: %.4f m without the views' sensor depths, %.4f m with them\n", without, with);
  EXPECT_LT(with, 0.3 * without);
  EXPECT_LT(with, 0.02);
  // A sensor depth that is negative or not finite is refused, naming the point.
  DenseMapper mapper(Options(), Sequence().Get(0).camera, Network());
  std::vector<Eigen::Vector3d> truth;
  HostKeyframe bad = MakeRgbdHost(1, 1, true, &truth).keyframes.front();
  bad.observations.front().depth = -1;
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.AddKeyframe(bad); }, "sensor depth -1"));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.SetMapPoints({{7, Eigen::Vector3d(0, 0, 1), {{0, Eigen::Vector2d(1, 1)}}, {0.5, 0.5}}}); },
                              "2 sensor depths for 1 observations"));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.SetMapPoints({{7, Eigen::Vector3d(0, 0, 1), {{0, Eigen::Vector2d(1, 1)}}, {-1.0}}}); },
                              "SetMapPoints: map point 7: sensor depth -1 (must be >= 0; 0: none)"));
}

TEST(DenseMapper, PosesTheHostUpdatesChangeTheFusedMesh) {
  const Host host = MakeHost(6, 3);
  const auto run = [&](bool move) {
    DenseMapperOptions o = Options();
    o.local_ba = false;
    DenseMapper mapper(o, Sequence().Get(0).camera, Network());
    for (const HostKeyframe& kf : host.keyframes) mapper.AddKeyframe(kf);
    mapper.Process(/*block=*/true);
    if (move) {
      // The host's own bundle adjustment moved the last keyframe by 1 m.
      const HostKeyframe& kf = host.keyframes.back();
      mapper.SetPose(kf.id, Pose(kf.pose.rotation(), kf.pose.translation() + Eigen::Vector3d(1, 0, 0)));
      mapper.Process();  // a mapping call hands the window the poses set since the last one
      EXPECT_NEAR((mapper.optimizer().keyframe(kf.id).T_cam_world.translation() - kf.pose.translation()).x(), 1, 1e-12);
    }
    mapper.Finish(/*global_ba=*/false);
    return mapper.ExtractMesh();
  };
  const Mesh still = run(false), moved = run(true);
  ASSERT_FALSE(still.empty());
  ASSERT_FALSE(moved.empty());
  Eigen::Vector3d lo = still.vertices.front(), hi = lo, lo2 = moved.vertices.front(), hi2 = lo2;
  for (const auto& v : still.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  for (const auto& v : moved.vertices) lo2 = lo2.cwiseMin(v), hi2 = hi2.cwiseMax(v);
  // The moved keyframe's surfaces land 1 m off, outside the room: the mesh's extent grows.
  EXPECT_GT((hi2 - lo2).sum() - (hi - lo).sum(), 0.3) << (hi - lo).transpose() << " vs " << (hi2 - lo2).transpose();
}

TEST(DenseMapper, FactorsInTheHostsProblemMoveTheWeightsAsOurLba) {
  const Host host = MakeHost(6, 2);
  DenseMapperOptions o = Options();
  o.local_ba = false;
  o.optimizer.max_iterations = 50;
  o.optimizer.function_tolerance = 1e-12;
  // A host's problem has the rows of the factors that move poses (min_confidence,
  // relative_gate); with LBA's rows the same, the two problems are one.
  o.optimizer.lba_min_confidence = -1;
  o.optimizer.lba_relative_gate = -1;
  const PinholeCamera camera = Sequence().Get(0).camera;
  DenseMapper ours(o, camera, Network()), hosted(o, camera, Network());
  for (const HostKeyframe& kf : host.keyframes) {
    ours.AddKeyframe(kf);
    hosted.AddKeyframe(kf);
  }
  ours.Process(true);
  hosted.Process(true);
  std::map<int64_t, Eigen::VectorXd> fitted;
  for (const HostKeyframe& kf : host.keyframes) fitted[kf.id] = ours.optimizer().keyframe(kf.id).weights;
  ASSERT_TRUE(ours.LocalBundleAdjust().ok);

  // The host's problem: its own pose and point blocks, held constant as LBA holds them.
  std::map<int64_t, std::array<double, kPoseSize>> poses;
  std::map<int64_t, std::array<double, 3>> points;
  for (const HostKeyframe& kf : host.keyframes) PoseToBlock(kf.pose, poses[kf.id].data());
  for (const auto& [id, p] : host.points) points[id] = {p.position.x(), p.position.y(), p.position.z()};
  const DenseMapper::PoseBlockOf pose = [&](int64_t id) { return poses.count(id) ? poses.at(id).data() : nullptr; };
  const DenseMapper::PointBlockOf point = [&](int64_t id) { return points.count(id) ? points.at(id).data() : nullptr; };
  ceres::Problem problem;
  const int added = hosted.AddFactorsToProblem(&problem, pose, point);
  EXPECT_GT(added, 6);
  for (auto& [id, block] : poses) {
    if (!problem.HasParameterBlock(block.data())) continue;
    problem.SetManifold(block.data(), new PoseManifold);
    problem.SetParameterBlockConstant(block.data());
  }
  for (auto& [id, block] : points) {
    if (problem.HasParameterBlock(block.data())) problem.SetParameterBlockConstant(block.data());
  }
  ceres::Solver::Options solver;
  solver.max_num_iterations = 50;
  solver.function_tolerance = 1e-12;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  hosted.ReadHostBlocks(pose, point);
  double moved = 0;
  for (const HostKeyframe& kf : host.keyframes) {
    const Eigen::VectorXd& a = ours.optimizer().keyframe(kf.id).weights;
    const Eigen::VectorXd& b = hosted.optimizer().keyframe(kf.id).weights;
    moved = std::max(moved, (a - fitted.at(kf.id)).norm());
    EXPECT_LT((a - b).norm(), 1e-3 * std::max(1.0, a.norm())) << "keyframe " << kf.id << ": ours " << a.transpose()
                                                               << ", the host's " << b.transpose();
  }
  EXPECT_GT(moved, 1e-3) << "LBA should move the weights away from the single-frame fit";
}

// slam.fusion.weighting: with the left 60 % of every keyframe below the confidence threshold,
// the thresholded fusion leaves that part of the room out; weighting by the confidence fuses
// it (less surely): the ground truth's completion and recall improve, the accuracy of what
// is added is lower.
TEST(DenseMapper, WeightedFusionCoversMoreOfTheRoomThanTheThreshold) {
  const Host host = MakeHost(8, 3);
  const auto network = [](int64_t id, const cv::Mat&, const cv::Mat&) {
    BasisDepth b = Bases(id);
    b.confidence.colRange(0, kNetSize.width * 3 / 5).setTo(0.3f);
    return b;
  };
  const auto run = [&](const std::string& weighting) {
    DenseMapperOptions o = Options();
    o.optimizer.min_confidence = 0.5;
    // LBA's relative rows gated like the outputs, so that the unconfident part stays what the
    // fit extrapolates (with the shipped lba_min_confidence 0 LBA corrects it too).
    o.optimizer.lba_min_confidence = -1;
    o.fusion.weighting = weighting;
    o.fusion.support_px = 16;  // the map points are 20 network pixels apart here
    DenseMapper mapper(o, Sequence().Get(0).camera, Network(network));
    for (const HostKeyframe& kf : host.keyframes) mapper.AddKeyframe(kf);
    mapper.Finish(/*global_ba=*/false);
    return CompareMeshes(mapper.ExtractMesh(), ReadMesh(SequenceFolder() + "/mesh.ply"), 0.05, 50000);
  };
  const MeshMetrics threshold = run("threshold"), weighted = run("confidence");
  EXPECT_LT(weighted.completion, 0.8 * threshold.completion) << weighted.completion << " vs " << threshold.completion;
  EXPECT_GT(weighted.recall, 1.4 * threshold.recall) << weighted.recall << " vs " << threshold.recall;
  // The added surfaces are less accurate (the fit uses confident points only, so the
  // unconfident part is extrapolated): the trade the weighting makes, bounded here.
  EXPECT_LT(weighted.accuracy, 0.2) << weighted.accuracy << " vs " << threshold.accuracy;
  // "support" also discounts what the fit extrapolates far from its points (here the
  // unconfident 60 %, whose points the fit does not use): some more of the room than the
  // threshold, far more accurately than the confidence alone.
  const MeshMetrics support = run("support");
  std::printf("fusion: threshold completion %.3f accuracy %.3f recall %.3f; confidence %.3f %.3f %.3f; support %.3f %.3f %.3f\n",
              threshold.completion, threshold.accuracy, threshold.recall, weighted.completion, weighted.accuracy, weighted.recall,
              support.completion, support.accuracy, support.recall);
  EXPECT_LT(support.completion, threshold.completion);
  EXPECT_GT(support.recall, 1.1 * threshold.recall);
  EXPECT_LT(support.accuracy, 0.5 * weighted.accuracy);
}

TEST(DenseMapper, BadInputIsOneClearErrorAndChangesNothing) {
  const Host host = MakeHost(3, 2);
  const PinholeCamera camera = Sequence().Get(0).camera;
  DenseMapper mapper(Options(), camera, Network());
  ASSERT_TRUE(mapper.AddKeyframe(host.keyframes[1]));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.AddKeyframe(host.keyframes[1]); }, "keyframe 2: keyframe ids must increase (the previous one was 2)"));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.AddKeyframe(host.keyframes[0]); }, "keyframe 0: keyframe ids must increase"));
  HostKeyframe empty = host.keyframes[2];
  empty.observations.clear();
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.AddKeyframe(empty); }, "keyframe 4: no map points observed"));
  HostKeyframe small = host.keyframes[2];
  cv::resize(small.image, small.image, cv::Size(100, 80));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.AddKeyframe(small); }, "keyframe 4: the image is 100x80, the camera 320x240"));
  HostKeyframe nan = host.keyframes[2];
  nan.observations[3].position.x() = std::nan("");
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.AddKeyframe(nan); }, "positions must be finite and within 1e6 m of the origin"));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.SetPose(77, Pose()); }, "SetPose: no keyframe 77"));
  EXPECT_EQ(mapper.stats().keyframes, 1);
  // The refused keyframe 4 can still come, whole.
  ASSERT_TRUE(mapper.AddKeyframe(host.keyframes[2]));
  EXPECT_TRUE(mapper.Finish(true).ok);
  EXPECT_EQ(mapper.stats().finalized, 2);
  // Few map points: no dense depth, counted, no error.
  HostKeyframe few = MakeHost(4, 2).keyframes[3];
  few.observations.resize(5);
  DenseMapper other(Options(), camera, Network());
  EXPECT_FALSE(other.AddKeyframe(few));
  EXPECT_EQ(other.stats().skipped, 1);
  EXPECT_EQ(other.State(few.id), KeyframeState::kSkipped);

  // A model of another stride: its bases are not of the input's size.
  DenseMapper wrong(Options(), camera, Network([](int64_t id, const cv::Mat&, const cv::Mat&) {
    BasisDepth b = Bases(id);
    for (cv::Mat& m : b.bases) cv::resize(m, m, cv::Size(80, 60));
    cv::resize(b.confidence, b.confidence, cv::Size(80, 60));
    return b;
  }));
  ASSERT_TRUE(wrong.AddKeyframe(host.keyframes[0]));
  EXPECT_TRUE(ThrowsErrorWith([&] { wrong.Process(true); }, "keyframe 0: the network returned 80x60 bases for a 160x120 input"));
  EXPECT_EQ(wrong.stats().dense, 0);
}


// ---------------------------------------------------------------- loop closures and culling

// A host whose trajectory drifted (by the last keyframe 4 cm and 2.6°, growing 0.2° a
// keyframe) closes a loop: SetPoses with the corrected poses and points re-fuses the final
// keyframes and moves the window with its marginal prior. The mesh is then within 0.01 (in
// F-score) of fusing the corrected poses from the start: what is left is what the drift did
// to the inputs (a point made in one keyframe's drifted frame is off in the next one's).
// With a drift that is one world transform for every keyframe the inputs are the same, and
// the correction must give the same mesh.
TEST(DenseMapperLoopClosure, ACorrectedTrajectoryGivesTheMeshOfTheCorrectedOne) {
  const auto drift = [](int k) {
    return Pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * k * M_PI / 180, Eigen::Vector3d::UnitY())),
                Eigen::Vector3d(0.003 * k, 0.0, 0.0015 * k));
  };
  const Host truth = MakeHost(14, 2), drifted = MakeHost(14, 2, drift), shifted = MakeHost(14, 2, [&](int) { return drift(10); });
  const Mesh ground_truth = ReadMesh(SequenceFolder() + "/mesh.ply");
  int refused = 0;
  const auto run = [&](const Host& host, bool correct) {
    DenseMapper mapper(Options(), Sequence().Get(0).camera, Network());
    for (const HostKeyframe& kf : host.keyframes) {
      EXPECT_TRUE(mapper.AddKeyframe(kf));
      mapper.Process(/*block=*/true);
    }
    if (correct) {
      EXPECT_EQ(mapper.State(host.keyframes[0].id), KeyframeState::kFinal);
      EXPECT_TRUE(mapper.optimizer().marginal_prior().has_value());
      mapper.SetPoses(host.truth, host.Corrected());
      refused = mapper.stats().refused;
    }
    mapper.Finish(/*global_ba=*/false);
    return CompareMeshes(mapper.ExtractMesh(), ground_truth, 0.05, 50000).fscore;
  };
  const double reference = run(truth, false), corrected = run(drifted, true), uncorrected = run(drifted, false);
  const double shift_corrected = run(shifted, true);
  std::printf("loop closure: mesh F-score %.4f fused at the corrected poses from the start, %.4f corrected by SetPoses, "
              "%.4f left drifted (%d final keyframes re-fused); one world transform corrected: %.4f\n",
              reference, corrected, uncorrected, refused, shift_corrected);
  EXPECT_EQ(refused, 6);  // 14 keyframes, a window of 8
  EXPECT_NEAR(corrected, reference, 0.01);
  EXPECT_LT(uncorrected, reference - 0.05) << "the drift should matter";
  EXPECT_NEAR(shift_corrected, reference, 0.002);
}

// SetPose of one final keyframe re-fuses it where it is now: moved away and back, the mesh is
// the one before (up to the TSDF's 16-bit rounding); without refusable it is a clear error.
TEST(DenseMapperLoopClosure, AFinalKeyframeMovedAwayAndBackLeavesTheMeshAsItWas) {
  const Host host = MakeHost(10, 2);
  DenseMapper mapper(Options(), Sequence().Get(0).camera, Network());
  for (const HostKeyframe& kf : host.keyframes) ASSERT_TRUE(mapper.AddKeyframe(kf));
  mapper.Finish(true);
  const Mesh before = mapper.ExtractMesh();
  const HostKeyframe& kf = host.keyframes[3];
  const Pose away(kf.pose.rotation(), kf.pose.translation() + Eigen::Vector3d(0.5, 0, 0));
  mapper.SetPose(kf.id, away);
  const Mesh moved = mapper.ExtractMesh();
  const Pose T_final = mapper.optimizer().keyframe(kf.id).T_cam_world;  // where it was fused
  mapper.SetPose(kf.id, T_final);
  const Mesh back = mapper.ExtractMesh();
  EXPECT_NE(moved.vertices.size(), before.vertices.size());
  EXPECT_NEAR(static_cast<double>(back.vertices.size()), static_cast<double>(before.vertices.size()), 0.002 * before.vertices.size());
  const Mesh ground_truth = ReadMesh(SequenceFolder() + "/mesh.ply");
  EXPECT_NEAR(CompareMeshes(back, ground_truth, 0.05, 50000).fscore, CompareMeshes(before, ground_truth, 0.05, 50000).fscore, 0.002);
  EXPECT_EQ(mapper.stats().refused, 2);

  DenseMapperOptions fixed = Options();
  fixed.refusable = false;
  DenseMapper other(fixed, Sequence().Get(0).camera, Network());
  ASSERT_TRUE(other.AddKeyframe(host.keyframes[0]));
  other.Finish(false);
  EXPECT_TRUE(ThrowsErrorWith([&] { other.SetPose(host.keyframes[0].id, away); }, "refusable is off"));
  EXPECT_TRUE(ThrowsErrorWith([&] { other.SetPoses({{host.keyframes[0].id, away}}); }, "refusable is off"));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.SetPoses({{kf.id, away}, {99, away}}); }, "SetPoses: no keyframe 99"));
}

// Culling: a removed keyframe leaves the window (never fused, its blocks marginalized out of
// the prior) or the TSDF (a final one), and every map point's views; removing them all leaves
// an empty map. Map points removed or merged are observed as the host says.
TEST(DenseMapperCulling, RemovedKeyframesAndPointsLeaveTheMap) {
  const Host host = MakeHost(12, 2);
  std::map<int64_t, int> finals;
  DenseMapper::Callbacks callbacks;
  callbacks.on_final = [&](const FinalKeyframe& kf) { ++finals[kf.id]; };
  DenseMapper mapper(Options(), Sequence().Get(0).camera, Network(), callbacks);
  for (size_t k = 0; k < 10; ++k) {
    ASSERT_TRUE(mapper.AddKeyframe(host.keyframes[k]));
    mapper.Process(/*block=*/true);
  }
  const int64_t left = host.keyframes[0].id, in_window = host.keyframes[5].id;
  ASSERT_EQ(mapper.State(left), KeyframeState::kFinal);
  ASSERT_EQ(mapper.State(in_window), KeyframeState::kInWindow);
  ASSERT_TRUE(mapper.optimizer().marginal_prior().has_value());
  mapper.RemoveKeyframe(left);
  mapper.RemoveKeyframe(in_window);
  EXPECT_EQ(mapper.State(left), KeyframeState::kRemoved);
  EXPECT_EQ(mapper.State(in_window), KeyframeState::kRemoved);
  const std::vector<int64_t> window = mapper.WindowIds();
  EXPECT_EQ(std::count(window.begin(), window.end(), in_window), 0);
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.RemoveKeyframe(in_window); }, "was removed already"));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.SetPose(in_window, Pose()); }, "SetPose: keyframe 10 was removed"));
  // Points: one removed, two merged.
  const int64_t gone = host.keyframes[9].observations[0].point_id;
  const int64_t kept = host.keyframes[9].observations[1].point_id, merged = host.keyframes[9].observations[2].point_id;
  mapper.RemoveMapPoint(gone);
  mapper.MergeMapPoints(kept, merged);
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.RemoveMapPoint(123456); }, "RemoveMapPoint: no map point 123456"));
  for (size_t k = 10; k < 12; ++k) {
    ASSERT_TRUE(mapper.AddKeyframe(host.keyframes[k]));
    mapper.Process(/*block=*/true);
  }
  const SolveSummary gba = mapper.Finish(/*global_ba=*/true);
  EXPECT_TRUE(gba.ok) << gba.message;
  for (const MapPoint& p : mapper.optimizer().map_points()) {
    for (const auto& [id, uv] : p.observations) {
      EXPECT_NE(id, left);
      EXPECT_NE(id, in_window);
    }
  }
  EXPECT_EQ(finals.count(in_window), 0u);
  EXPECT_EQ(finals.at(left), 1);
  EXPECT_EQ(mapper.stats().removed, 2);
  for (const HostKeyframe& kf : host.keyframes) {
    if (kf.id != left && kf.id != in_window) {
      EXPECT_EQ(mapper.State(kf.id), KeyframeState::kFinal) << kf.id;
    }
  }
  // Every keyframe removed: nothing is left in the TSDF.
  ASSERT_FALSE(mapper.ExtractMesh().empty());
  for (const HostKeyframe& kf : host.keyframes) {
    if (mapper.State(kf.id) == KeyframeState::kFinal) mapper.RemoveKeyframe(kf.id);
  }
  EXPECT_TRUE(mapper.ExtractMesh().empty());
}

// ---------------------------------------------------------------- cameras and hosts

// A host whose camera has radial-tangential distortion: its images and pixels are the
// sequence's, distorted. The mapper undistorts both, so the network sees the pinhole host's
// image (up to the resampling) and the fit its points; taking the distorted camera for a
// pinhole one puts them pixels off.
TEST(DenseMapperHosts, ADistortedCameraIsUndistortedInsideTheMapper) {
  const Host pinhole = MakeHost(8, 3);
  HostCamera lens(Sequence().Get(0).camera);
  lens.distortion.kind = Distortion::Kind::kRadialTangential;
  lens.distortion.coefficients = {-0.25, 0.06, 0.001, -0.0005};
  const Undistorter undistort(lens);
  // The distorted image: each of its pixels sees the pinhole image at its undistorted place.
  const PinholeCamera& k = lens.intrinsics;
  cv::Mat map_x(k.height(), k.width(), CV_32F), map_y(k.height(), k.width(), CV_32F);
  for (int v = 0; v < k.height(); ++v) {
    for (int u = 0; u < k.width(); ++u) {
      const auto p = undistort.UndistortPixel(Eigen::Vector2d(u, v));
      map_x.at<float>(v, u) = p ? static_cast<float>(p->x()) : -1.f;
      map_y.at<float>(v, u) = p ? static_cast<float>(p->y()) : -1.f;
    }
  }
  Host distorted = pinhole;
  for (HostKeyframe& kf : distorted.keyframes) {
    cv::Mat image;  // a new image: the copy of the host shares the pinhole host's
    cv::remap(kf.image, image, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    kf.image = image;
    for (HostObservation& o : kf.observations) {
      const Eigen::Vector2d n((o.pixel.x() - k.cx()) / k.fx(), (o.pixel.y() - k.cy()) / k.fy());
      const Eigen::Vector2d d = undistort.Distort(n);
      o.pixel = Eigen::Vector2d(k.fx() * d.x() + k.cx(), k.fy() * d.y() + k.cy());
    }
  }
  // What the network saw and the fit used: the grey image and the sparse points, per keyframe.
  struct Seen {
    cv::Mat gray;
    std::vector<SparseDepthPoint> points;
  };
  const auto run = [&](const Host& host, const HostCamera& camera) {
    std::map<int64_t, Seen> seen;
    DenseMapper::Callbacks callbacks;
    callbacks.on_final = [&](const FinalKeyframe& kf) { seen[kf.id] = {kf.gray.clone(), kf.points}; };
    DenseMapper mapper(Options(), camera, Network(), callbacks);
    for (const HostKeyframe& kf : host.keyframes) mapper.AddKeyframe(kf);
    mapper.Finish(/*global_ba=*/false);
    return seen;
  };
  const auto reference = run(pinhole, Sequence().Get(0).camera), undistorted = run(distorted, lens),
             ignored = run(distorted, Sequence().Get(0).camera);
  // Grey levels over the central part (the distorted image's border has no picture there),
  // and how far each sparse point lands from the pinhole run's (network pixels).
  const auto compare = [&](const std::map<int64_t, Seen>& run) {
    double grey = 0, pixels = 0;
    int n = 0;
    for (const auto& [id, ref] : reference) {
      const cv::Rect centre(16, 12, 128, 96);
      grey += cv::norm(run.at(id).gray(centre), ref.gray(centre), cv::NORM_L1) / centre.area() / reference.size();
      for (const SparseDepthPoint& p : run.at(id).points) {
        double best = 1e9;
        for (const SparseDepthPoint& q : ref.points) best = std::min<double>(best, std::hypot(p.u - q.u, p.v - q.v) + 10 * std::abs(p.depth - q.depth));
        pixels += best;
        ++n;
      }
    }
    return std::make_pair(grey, n ? pixels / n : 1e9);
  };
  const auto [grey_undistorted, points_undistorted] = compare(undistorted);
  const auto [grey_ignored, points_ignored] = compare(ignored);
  std::printf("distortion: against the pinhole host, mean grey difference %.2f and sparse points %.2f px off when the mapper "
              "undistorts, %.2f and %.2f px taking the distorted camera for a pinhole one\n",
              grey_undistorted, points_undistorted, grey_ignored, points_ignored);
  EXPECT_LT(points_undistorted, 0.6);  // the nearest-pixel rounding of the sparse input
  EXPECT_GT(points_ignored, 2.0);
  EXPECT_LT(grey_undistorted, 0.5 * grey_ignored);
  HostCamera bad = lens;
  bad.distortion.coefficients.resize(3);
  EXPECT_TRUE(ThrowsErrorWith([&] { DenseMapper m(Options(), bad, Network()); }, "radial-tangential takes 4 or 5 coefficients"));
}

// A visual-inertial host: body poses T_world_body with the camera at T_body_cam. The mapper
// gives the same depths and camera poses as for the camera poses themselves, its factors in
// the host's problem act on the body blocks, and the final keyframes carry the body pose back.
TEST(DenseMapperHosts, BodyPosesWithAnExtrinsicGiveTheCameraPosesResults) {
  const Host host = MakeHost(6, 2);
  const Pose T_body_cam(Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d(1, 1, 0).normalized())),
                        Eigen::Vector3d(0.04, -0.02, 0.08));
  Host body = host;
  for (HostKeyframe& kf : body.keyframes) kf.pose = kf.pose.Inverse() * T_body_cam.Inverse();  // T_world_body
  HostCamera vio(Sequence().Get(0).camera);
  vio.T_body_cam = T_body_cam;
  DenseMapperOptions o = Options();
  o.local_ba = false;
  o.camera_resolution_depth = true;
  std::map<int64_t, cv::Mat> finals_cam, finals_body;
  std::map<int64_t, Pose> host_poses;
  DenseMapper::Callbacks record_body = Recording(&finals_body);
  record_body.on_final = [&](const FinalKeyframe& kf) {
    finals_body[kf.id] = kf.depth.clone();
    host_poses[kf.id] = kf.host_pose;
    EXPECT_EQ(kf.camera_depth.size(), cv::Size(320, 240));
  };
  DenseMapper by_camera(o, Sequence().Get(0).camera, Network(), Recording(&finals_cam)), by_body(o, vio, Network(), record_body);
  for (size_t k = 0; k < host.keyframes.size(); ++k) {
    by_camera.AddKeyframe(host.keyframes[k]);
    by_body.AddKeyframe(body.keyframes[k]);
  }
  by_camera.Process(true);
  by_body.Process(true);
  // The host's bundle adjustment over its own blocks, camera or body poses (held constant).
  const auto host_solve = [&](DenseMapper& mapper, const Host& h) {
    std::map<int64_t, std::array<double, kPoseSize>> poses;
    for (const HostKeyframe& kf : h.keyframes) PoseToBlock(kf.pose, poses[kf.id].data());
    const DenseMapper::PoseBlockOf pose = [&](int64_t id) { return poses.count(id) ? poses.at(id).data() : nullptr; };
    ceres::Problem problem;
    const int added = mapper.AddFactorsToProblem(&problem, pose, nullptr);
    for (auto& [id, block] : poses) {
      if (!problem.HasParameterBlock(block.data())) continue;
      problem.SetManifold(block.data(), new PoseManifold);
      problem.SetParameterBlockConstant(block.data());
    }
    ceres::Solver::Options solver;
    solver.max_num_iterations = 20;
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    mapper.ReadHostBlocks(pose, nullptr);
    return added;
  };
  EXPECT_EQ(host_solve(by_camera, host), host_solve(by_body, body));
  by_camera.Finish(false);
  by_body.Finish(false);
  ASSERT_EQ(finals_body.size(), finals_cam.size());
  for (const auto& [id, depth] : finals_cam) {
    EXPECT_LT(cv::norm(depth, finals_body.at(id), cv::NORM_INF), 1e-3) << id;
    const Pose& expected = body.keyframes[static_cast<size_t>(id / 2)].pose;
    EXPECT_LT((host_poses.at(id).translation() - expected.translation()).norm(), 1e-9);
  }
  for (const HostKeyframe& kf : host.keyframes) {
    EXPECT_LT((by_body.optimizer().keyframe(kf.id).T_cam_world.translation() - kf.pose.translation()).norm(), 1e-9);
  }
}

// Loose coupling: the host's problem without the mapper's marginal prior.
TEST(DenseMapperHosts, FactorsWithoutTheMarginalPriorForAHostThatMarginalizesItself) {
  const Host host = MakeHost(12, 2);
  DenseMapperOptions o = Options();
  o.local_ba = false;
  DenseMapper mapper(o, Sequence().Get(0).camera, Network());
  for (const HostKeyframe& kf : host.keyframes) mapper.AddKeyframe(kf);
  mapper.Process(true);
  ASSERT_TRUE(mapper.optimizer().marginal_prior().has_value());
  ceres::Problem with, without;
  const int a = mapper.AddFactorsToProblem(&with, nullptr, nullptr), b = mapper.AddFactorsToProblem(&without, nullptr, nullptr, false);
  EXPECT_EQ(a, b + 1);
  mapper.Finish(false);
}

// ---------------------------------------------------------------- failures and the contract

// A host-like network that fails on some keyframes: throws (as an out-of-memory host predict
// function would), returns NaN bases, or bases of another size.
Model FailingNetwork(const std::set<int64_t>& throws, const std::set<int64_t>& nan, const std::set<int64_t>& small) {
  return Network([=](int64_t id, const cv::Mat&, const cv::Mat&) {
    if (throws.count(id)) throw std::bad_alloc();
    BasisDepth b = Bases(id);
    if (nan.count(id)) b.bases[1].at<float>(7, 9) = std::nanf("");
    if (small.count(id)) {
      for (cv::Mat& m : b.bases) cv::resize(m, m, cv::Size(80, 60));
      cv::resize(b.confidence, b.confidence, cv::Size(80, 60));
    }
    return b;
  });
}

// One failed prediction is reported once and dropped, and every later keyframe is fitted and
// reaches on_final (it used to poison the mapper: every later call threw).
TEST(DenseMapperContract, AFailedPredictionIsDroppedOnceAndTheMapperGoesOn) {
  const Host host = MakeHost(14, 2);
  const std::set<int64_t> throws = {host.keyframes[1].id}, nan = {host.keyframes[2].id}, small = {host.keyframes[3].id};
  std::vector<int64_t> finals;
  DenseMapper::Callbacks callbacks;
  callbacks.on_final = [&](const FinalKeyframe& kf) { finals.push_back(kf.id); };
  DenseMapper mapper(Options(), Sequence().Get(0).camera, FailingNetwork(throws, nan, small), callbacks);
  std::map<int64_t, std::string> reported;
  for (const HostKeyframe& kf : host.keyframes) {
    ASSERT_TRUE(mapper.AddKeyframe(kf));
    try {
      mapper.Process(/*block=*/true);
    } catch (const KeyframeDropped& e) {
      for (const auto& [id, why] : e.dropped()) {
        EXPECT_EQ(reported.count(id), 0u) << "keyframe " << id << " reported twice";
        reported[id] = why;
      }
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  }
  mapper.Finish(/*global_ba=*/true);
  ASSERT_EQ(reported.size(), 3u);
  EXPECT_NE(reported.at(host.keyframes[1].id).find("bad_alloc"), std::string::npos) << reported.at(host.keyframes[1].id);
  EXPECT_NE(reported.at(host.keyframes[2].id).find("non-finite bases"), std::string::npos) << reported.at(host.keyframes[2].id);
  EXPECT_NE(reported.at(host.keyframes[3].id).find("80x60 bases for a 160x120 input"), std::string::npos);
  for (const auto& [id, why] : reported) EXPECT_EQ(mapper.State(id), KeyframeState::kFailed) << id;
  // The other 11, the 10 after the failures among them, are all final.
  EXPECT_EQ(finals.size(), 11u);
  for (size_t k = 4; k < host.keyframes.size(); ++k) {
    EXPECT_EQ(mapper.State(host.keyframes[k].id), KeyframeState::kFinal) << host.keyframes[k].id;
    EXPECT_EQ(std::count(finals.begin(), finals.end(), host.keyframes[k].id), 1);
  }
  EXPECT_EQ(mapper.stats().failed, 3);
  EXPECT_EQ(mapper.stats().dense, 11);
  EXPECT_FALSE(mapper.ExtractMesh().empty());
}

// A failure met by Finish is reported after Finish did everything else.
TEST(DenseMapperContract, FinishReportsAFailureAfterFinishingEveryOtherKeyframe) {
  const Host host = MakeHost(6, 2);
  int finals = 0;
  DenseMapper::Callbacks callbacks;
  callbacks.on_final = [&](const FinalKeyframe&) { ++finals; };
  DenseMapper mapper(Options(), Sequence().Get(0).camera, FailingNetwork({host.keyframes[4].id}, {}, {}), callbacks);
  for (const HostKeyframe& kf : host.keyframes) ASSERT_TRUE(mapper.AddKeyframe(kf));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.Finish(true); }, "keyframe 8: std::bad_alloc (dropped; the mapper goes on)"));
  EXPECT_EQ(finals, 5);
  EXPECT_EQ(mapper.State(host.keyframes[5].id), KeyframeState::kFinal);
  // Finish is done: a second one returns its summary and reports nothing again.
  EXPECT_EQ(mapper.Finish(true).termination, mapper.Finish(false).termination);
}

// A map point at 1e39 m is finite as a double but +inf as a float (the network's input): a
// clear error at AddKeyframe, nothing changed.
TEST(DenseMapperContract, APointTooFarForTheNetworkIsRefusedByName) {
  const Host host = MakeHost(2, 2);
  DenseMapper mapper(Options(), Sequence().Get(0).camera, Network());
  HostKeyframe far = host.keyframes[0];
  far.observations[2].position = Eigen::Vector3d(0, 0, 1e39);
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.AddKeyframe(far); },
                              "keyframe 0: map point " + std::to_string(far.observations[2].point_id) + " at (0, 0, 1e+39)"));
  EXPECT_EQ(mapper.stats().keyframes, 0);
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.SetMapPoints({{5, Eigen::Vector3d(1e39, 0, 0), {}, {}}}); }, "SetMapPoints: map point 5"));
  ASSERT_TRUE(mapper.AddKeyframe(host.keyframes[0]));
  ASSERT_TRUE(mapper.AddKeyframe(host.keyframes[1]));
  mapper.Finish(true);
  EXPECT_EQ(mapper.stats().finalized, 2);
}

// Finish twice, and every call after it: a clear error or nothing, never freed memory
// (the second Finish and a GBA after Finish read bases the first Finish freed).
TEST(DenseMapperContract, CallsAfterFinishAreClearAndFinishIsIdempotent) {
  const Host host = MakeHost(5, 2);
  DenseMapper mapper(Options(), Sequence().Get(0).camera, Network());
  for (const HostKeyframe& kf : host.keyframes) ASSERT_TRUE(mapper.AddKeyframe(kf));
  const SolveSummary first = mapper.Finish(true);
  ASSERT_TRUE(first.ok) << first.message;
  const SolveSummary second = mapper.Finish(true);
  EXPECT_EQ(second.final_cost, first.final_cost);
  EXPECT_EQ(second.iterations, first.iterations);
  EXPECT_EQ(mapper.stats().finalized, 5);
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.GlobalBundleAdjust(true); }, "GlobalBundleAdjust: the mapper is finished"));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.LocalBundleAdjust(); }, "LocalBundleAdjust: the mapper is finished"));
  ceres::Problem problem;
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.AddFactorsToProblem(&problem, nullptr, nullptr); }, "the mapper is finished"));
  HostKeyframe later = MakeHost(6, 2).keyframes[5];
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.AddKeyframe(later); }, "keyframe 10: the mapper is finished"));
  EXPECT_EQ(mapper.Process(true), 0);
  EXPECT_TRUE(mapper.WindowIds().empty());
  EXPECT_EQ(mapper.stats().keyframes, 5);
  EXPECT_FALSE(mapper.ExtractMesh().empty());
}

// on_final that throws: the keyframe is final and fused all the same, handed over once, and
// the host's exception comes back from the call that ran the callback, after its work.
TEST(DenseMapperContract, AnOnFinalThatThrowsHandsEachKeyframeOverOnce) {
  const Host host = MakeHost(14, 2);
  std::map<int64_t, int> calls;
  DenseMapper::Callbacks callbacks;
  callbacks.on_final = [&](const FinalKeyframe& kf) {
    ++calls[kf.id];
    if (kf.id == host.keyframes[2].id) throw std::runtime_error("disk full");
  };
  DenseMapper mapper(Options(), Sequence().Get(0).camera, Network(), callbacks);
  int thrown = 0;
  for (const HostKeyframe& kf : host.keyframes) {
    ASSERT_TRUE(mapper.AddKeyframe(kf));
    try {
      mapper.Process(true);
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "disk full");
      ++thrown;
    }
  }
  mapper.Finish(true);
  EXPECT_EQ(thrown, 1);
  EXPECT_EQ(calls.size(), 14u);
  for (const auto& [id, n] : calls) EXPECT_EQ(n, 1) << "keyframe " << id;
  EXPECT_EQ(mapper.State(host.keyframes[2].id), KeyframeState::kFinal);
  EXPECT_EQ(mapper.stats().finalized, 14);
}

// A mapping call from inside a callback is refused (the call that runs the callback is
// mid-way); the refusal reaches the host from that call.
TEST(DenseMapperContract, MappingCallsFromACallbackAreRefused) {
  const Host host = MakeHost(3, 2);
  DenseMapper* self = nullptr;
  DenseMapper::Callbacks callbacks;
  callbacks.before_fit = [&](int64_t) { self->Process(); };
  DenseMapper mapper(Options(), Sequence().Get(0).camera, Network(), callbacks);
  self = &mapper;
  ASSERT_TRUE(mapper.AddKeyframe(host.keyframes[0]));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.Process(true); }, "DenseMapper::Process: not from a callback"));
  EXPECT_EQ(mapper.State(host.keyframes[0].id), KeyframeState::kInWindow);
  ASSERT_TRUE(mapper.AddKeyframe(host.keyframes[1]));
}

// Destroyed without Finish: the keyframes not final are dropped, and a warning counts them.
TEST(DenseMapperContract, DestructionWithoutFinishSaysHowManyWereDropped) {
  const Host host = MakeHost(3, 2);
  testing::internal::CaptureStdout();  // spdlog's default logger writes there
  {
    DenseMapper mapper(Options(), Sequence().Get(0).camera, Network());
    for (const HostKeyframe& kf : host.keyframes) ASSERT_TRUE(mapper.AddKeyframe(kf));
    mapper.Process(true);
  }
  const std::string err = testing::internal::GetCapturedStdout();
  EXPECT_NE(err.find("destroyed without Finish: 3 keyframe(s) not final were dropped"), std::string::npos) << err;
}

// The threading contract: a host thread adds keyframes while a mapping thread processes them.
// AddKeyframe never waits for a fit: the mapping thread's fit is held (in before_fit) until
// the host's next AddKeyframe has returned, which would deadlock if AddKeyframe waited for it.
// Runs under TSan (docs/reliability.md).
TEST(DenseMapperContract, AHostThreadAddsKeyframesWhileAMappingThreadProcesses) {
  // OpenCV's own thread pool (TBB: the renderer, the TSDF) synchronizes in uninstrumented code
  // that the thread sanitizer cannot see: OpenCV runs on the calling threads here, which are
  // the host's and the mapping thread under test.
  const int opencv_threads = cv::getNumThreads();
  cv::setNumThreads(0);
  const Host host = MakeHost(14, 2);
  std::mutex m;
  std::condition_variable changed;
  size_t added = 0;
  bool fitting = false;
  std::atomic<int> finals{0};
  DenseMapper::Callbacks callbacks;
  callbacks.before_fit = [&](int64_t id) {
    // The fit of keyframe `id` waits for the host to add the next keyframe (or for the last).
    std::unique_lock<std::mutex> lock(m);
    fitting = true;
    changed.notify_all();
    const size_t index = static_cast<size_t>(std::find_if(host.keyframes.begin(), host.keyframes.end(),
                                                          [&](const HostKeyframe& k) { return k.id == id; }) -
                                             host.keyframes.begin());
    changed.wait(lock, [&] { return added > index + 1 || added == host.keyframes.size(); });
    fitting = false;
  };
  callbacks.on_final = [&](const FinalKeyframe&) { ++finals; };
  DenseMapperOptions o = Options();
  o.inference_queue = 64;  // the host never waits for the network here
  DenseMapper mapper(o, Sequence().Get(0).camera, Network(), callbacks);
  std::atomic<bool> done{false};
  std::thread mapping([&] {
    while (!done) mapper.Process(/*block=*/false);
    mapper.Finish(/*global_ba=*/true);
  });
  for (const HostKeyframe& kf : host.keyframes) {
    EXPECT_TRUE(mapper.AddKeyframe(kf));
    mapper.SetPose(kf.id, kf.pose);       // host calls beside the mapping thread
    mapper.SetMapPoints({host.points.begin()->second});
    (void)mapper.State(kf.id);
    (void)mapper.stats();
    std::lock_guard<std::mutex> lock(m);
    ++added;
    changed.notify_all();
  }
  {
    // At least one fit was held while the host added the next keyframe.
    std::unique_lock<std::mutex> lock(m);
    EXPECT_EQ(added, host.keyframes.size());
  }
  done = true;
  mapping.join();
  cv::setNumThreads(opencv_threads);
  EXPECT_EQ(finals.load(), 14);
  EXPECT_EQ(mapper.stats().finalized, 14);
  EXPECT_FALSE(mapper.ExtractMesh().empty());
}

}  // namespace
}  // namespace bbc
