// The plug-in class (mapping/dense_mapper.h) driven as a host SLAM drives it: a short synthetic
// TUM sequence played with its ground-truth poses and the host's own map points (pixels on a
// grid with the sensor's depth, re-observed in later keyframes), bases built from the
// ground-truth depth with a per-keyframe error in place of a network. Every keyframe gets its
// depth; poses the host updates change the mesh; the weight factors in the host's own Ceres
// problem move the weights as our LBA does; bad input is one clear error and changes nothing.

#include "mapping/dense_mapper.h"

#include <ceres/problem.h>
#include <ceres/solver.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "data/dataset.h"
#include "slam/pose_manifold.h"
#include "synth/gt_bases.h"
#include "tests/support/synthetic_sequence.h"
#include "tests/support/test_support.h"

namespace bbc {
namespace {

namespace fs = std::filesystem;
using testing_support::ThrowsErrorWith;

const cv::Size kNetSize(160, 120);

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
};

// Frame `f` as the host's keyframe `id`: its image and ground-truth pose, no views yet.
HostKeyframe Unobserved(const Frame& f, int64_t id) {
  HostKeyframe kf;
  kf.id = id;
  kf.image = f.image;
  kf.T_cam_world = *f.T_cam_world;
  return kf;
}

Host MakeHost(int keyframes, int step) {
  Host host;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise;
  for (int k = 0; k < keyframes; ++k) {
    const Frame f = Sequence().Get(static_cast<size_t>(k * step));
    HostKeyframe kf = Unobserved(f, k * step);
    for (auto& [id, p] : host.points) {  // older points seen again
      const Eigen::Vector3d c = kf.T_cam_world * p.position;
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
        const Eigen::Vector3d X = kf.T_cam_world.Inverse() * (z * f.camera.Ray(uv));
        const int64_t id = static_cast<int64_t>(host.points.size()) + 1000 * k;
        host.points[id] = {id, X, {{kf.id, uv}}};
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

InferenceWorker::PredictFunction Network() {
  return [](int64_t id, const cv::Mat&, const cv::Mat&) { return Bases(id); };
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
  DenseMapper mapper(Options(), Sequence().Get(0).camera, kNetSize, Network(), callbacks);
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
// the poses against the relative factors of bases that are 8 % off (issue 26, item 1).
TEST(DenseMapper, GbaReducesAnInjectedPoseError) {
  const Host host = MakeHost(8, 3);
  std::map<int64_t, Pose> finals;
  DenseMapper::Callbacks callbacks;
  callbacks.on_final = [&](const FinalKeyframe& kf) { finals[kf.id] = kf.T_final; };
  DenseMapper mapper(Options(), Sequence().Get(0).camera, kNetSize, Network(), callbacks);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  const auto unit = [&] { return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized(); };
  std::map<int64_t, double> injected;  // camera-centre error handed to the mapper, m
  for (HostKeyframe kf : host.keyframes) {
    if (kf.id % 2 == 0 && kf.id > 0) {  // every other keyframe but the first: 3 cm, 0.5°
      const Pose delta(Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * M_PI / 180, unit())), 0.03 * unit());
      const Pose truth = kf.T_cam_world;
      kf.T_cam_world = delta * truth;
      injected[kf.id] = (kf.T_cam_world.Inverse().translation() - truth.Inverse().translation()).norm();
    }
    ASSERT_TRUE(mapper.AddKeyframe(kf)) << kf.id;
    mapper.Process();
  }
  ASSERT_FALSE(injected.empty());
  const SolveSummary gba = mapper.Finish(/*global_ba=*/true);
  ASSERT_TRUE(gba.ok) << gba.message;
  double before = 0, after = 0, others = 0;
  for (const HostKeyframe& kf : host.keyframes) {
    const double error = (finals.at(kf.id).Inverse().translation() - kf.T_cam_world.Inverse().translation()).norm();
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
      const Eigen::Vector3d c = kf.T_cam_world * (*truth)[i];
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
        const Pose world = kf.T_cam_world.Inverse();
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
    DenseMapper mapper(Options(), Sequence().Get(0).camera, kNetSize, Network());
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
  DenseMapper mapper(Options(), Sequence().Get(0).camera, kNetSize, Network());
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
    DenseMapper mapper(o, Sequence().Get(0).camera, kNetSize, Network());
    for (const HostKeyframe& kf : host.keyframes) mapper.AddKeyframe(kf);
    mapper.Process(/*block=*/true);
    if (move) {
      // The host's own bundle adjustment moved the last keyframe by 1 m.
      const HostKeyframe& kf = host.keyframes.back();
      mapper.SetPose(kf.id, Pose(kf.T_cam_world.rotation(), kf.T_cam_world.translation() + Eigen::Vector3d(1, 0, 0)));
      EXPECT_NEAR((mapper.optimizer().keyframe(kf.id).T_cam_world.translation() - kf.T_cam_world.translation()).x(), 1, 1e-12);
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
  const PinholeCamera camera = Sequence().Get(0).camera;
  DenseMapper ours(o, camera, kNetSize, Network()), hosted(o, camera, kNetSize, Network());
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
  for (const HostKeyframe& kf : host.keyframes) PoseToBlock(kf.T_cam_world, poses[kf.id].data());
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
// is added is lower (issue 26).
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
    o.fusion.weighting = weighting;
    o.fusion.support_px = 16;  // the map points are 20 network pixels apart here
    DenseMapper mapper(o, Sequence().Get(0).camera, kNetSize, network);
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
  DenseMapper mapper(Options(), camera, kNetSize, Network());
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
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.AddKeyframe(nan); }, "has a non-finite pixel or position"));
  EXPECT_TRUE(ThrowsErrorWith([&] { mapper.SetPose(77, Pose()); }, "SetPose: no keyframe 77"));
  EXPECT_EQ(mapper.stats().keyframes, 1);
  // The refused keyframe 4 can still come, whole.
  ASSERT_TRUE(mapper.AddKeyframe(host.keyframes[2]));
  EXPECT_TRUE(mapper.Finish(true).ok);
  EXPECT_EQ(mapper.stats().finalized, 2);
  // Few map points: no dense depth, counted, no error.
  HostKeyframe few = MakeHost(4, 2).keyframes[3];
  few.observations.resize(5);
  DenseMapper other(Options(), camera, kNetSize, Network());
  EXPECT_FALSE(other.AddKeyframe(few));
  EXPECT_EQ(other.stats().skipped, 1);
  EXPECT_EQ(other.State(few.id), KeyframeState::kSkipped);

  // A model of another stride: its bases are not of the input's size.
  DenseMapper wrong(Options(), camera, kNetSize, [](int64_t id, const cv::Mat&, const cv::Mat&) {
    BasisDepth b = Bases(id);
    for (cv::Mat& m : b.bases) cv::resize(m, m, cv::Size(80, 60));
    cv::resize(b.confidence, b.confidence, cv::Size(80, 60));
    return b;
  });
  ASSERT_TRUE(wrong.AddKeyframe(host.keyframes[0]));
  EXPECT_TRUE(ThrowsErrorWith([&] { wrong.Process(true); }, "keyframe 0: the network returned 80x60 bases for a 160x120 input"));
  EXPECT_EQ(wrong.stats().dense, 0);
}

}  // namespace
}  // namespace bbc
