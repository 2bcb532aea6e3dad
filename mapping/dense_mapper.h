#pragma once

// DenseMapper: BBC-Net's dense mapping as a plug-in for a host SLAM system (docs/design.md,
// "The plug-in"; the paper's §4 and Fig. 2). The host keeps its own tracking, poses and map
// points and calls, per keyframe:
//
//   mapper.AddKeyframe({id, image, T_cam_world, observations});   // never waits unless the
//                                                                   // inference queue is full
//   mapper.Process();        // fits the keyframes whose bases arrived (paper Eq. (4)–(6)),
//                            // adds them to the window, runs LBA, marginalizes, fuses
//   mapper.SetPose(id, T) / mapper.SetMapPoints(points);  // after the host's own optimization
//   mapper.AddFactorsToProblem(&problem, blocks); ceres::Solve(...); mapper.ReadHostBlocks(blocks);
//                            // or: the weight factors in the host's own bundle adjustment
//   mapper.Finish(/*global_ba=*/true);  // every keyframe's final depth, fused
//   mapper.ExtractMesh();
//
// The network runs on a worker thread (runtime/inference_worker.h): bases and confidence of
// a keyframe's grey image and the sparse depth of its map points, at the network's size.
// Everything is in that size's pixels inside; the host speaks in its camera's pixels.
// No LibTorch: the network comes in as a function (runtime/predictor.h makes one).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/camera.h"
#include "common/options.h"
#include "common/pose.h"
#include "common/timer.h"
#include "mesh/mesh.h"
#include "runtime/basis_depth.h"
#include "runtime/inference_worker.h"
#include "slam/optimizer.h"
#include "slam/pixel_selection.h"

namespace ceres {
class Problem;
}

namespace bbc {

struct DenseMapperOptions {
  // The SLAM side's choices over the optimizer's defaults (docs/design.md, "SLAM
  // integration", where each is measured):
  // - relative factors with σ = 0.3 m: with the optimizer's 0.05 m they outweigh the map
  //   points and the weights drift;
  // - reprojection σ = 0.15 px (network pixels) in GBA: the front end's tracks, re-tracked
  //   from the last keyframe, are that accurate; with 1 px the thousands of relative rows
  //   outweigh the few hundred reprojections and GBA's poses follow the network's depth
  //   errors, and 0.25 px (before the re-tracking) left mono's GBA worse than its front end
  //   on 7 of 12 sequences (with 0.15 px and the robust loss on the reprojections: 2 of 12);
  // - relative factors to the 2 most overlapping keyframes only: LBA with marginalization
  //   costs less than with all pairs, with the same depth and trajectory on the measured
  //   sequences (timings: BENCHMARKS.md, "LBA with two neighbours").
  // - sensor depth σ = 1.5 mm at 1 m (× depth²), a Kinect's axial noise, for the views an
  //   RGB-D host gives a depth (HostObservation::depth, HostMapPoint::depths).
  DenseMapperOptions() {
    optimizer.relative_sigma = 0.3;
    optimizer.reprojection_sigma_px = 0.15;
    optimizer.max_neighbours = 2;
    optimizer.sensor_depth_sigma = 0.0015;
  }
  // optimizer.min_confidence also masks every output depth and gates the single-frame fit
  // (the paper's confidence masking; one key for all of them).
  OptimizerOptions optimizer;
  // Samples of the relative depth factors per keyframe (slam/pixel_selection.h).
  PixelSelectionOptions pixels;
  FusionOptions fusion;
  // Keyframes with fewer usable map-point depths than this get no dense depth (counted).
  int min_sparse_points = 16;
  // Keyframes whose network prediction may wait at once; a full queue blocks AddKeyframe.
  int inference_queue = 4;
  // Our LBA over the window after each keyframe's fit (false: the host puts the factors into
  // its own bundle adjustment with AddFactorsToProblem).
  bool local_ba = true;
  // The single-frame fit's rule (common/fit_rule.h). Not a config key: set it from the model
  // (Predictor's ModelInfo::fit), so that each keyframe is fitted as the model was trained.
  FitRule fit;
  // The keys above at the level they are visited at (`bbc slam` puts them under slam.).
  void Visit(OptionsVisitor& v);
  // "" when valid, else "<key> = value: must be …" (keys bare, nested ones as optimizer.<key>,
  // pixels.<key>, fusion.<key>: the holder adds its section, common/options.h).
  std::string Validate() const;
};

// A map point seen in a keyframe: the host's id, its pixel in the keyframe's image, and its
// world position as the host has it now.
struct HostObservation {
  int64_t point_id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  // An RGB-D host's sensor depth at the pixel (metres; 0: none): GBA's sensor depth factor
  // (optimizer.sensor_depth_sigma).
  double depth = 0;
};

struct HostKeyframe {
  // Increasing from keyframe to keyframe.
  int64_t id = 0;
  // 8-bit grey or BGR, of the camera's size.
  cv::Mat image;
  Pose T_cam_world;
  std::vector<HostObservation> observations;
};

// A map point of the host after its optimization: position and every keyframe that observes
// it (keyframe id, pixel in that keyframe's image).
struct HostMapPoint {
  int64_t id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::vector<std::pair<int64_t, Eigen::Vector2d>> observations;
  // With observations: an RGB-D host's sensor depth at each (metres, same order; 0: none;
  // empty: none at all).
  std::vector<double> depths;
};

// A keyframe whose estimate is final (it left the window with marginalization, or Finish),
// as handed to the on_final callback; everything at the network's size. Valid during the
// call only: its bases and images are freed after it.
struct FinalKeyframe {
  int64_t id = 0;
  // BGR and grey at the network's size; the sparse input depth (CV_32F, 0 = none) and its points.
  cv::Mat image, gray, sparse;
  std::vector<SparseDepthPoint> points;
  const BasisDepth* bases = nullptr;
  // The single-frame fit, the last LBA estimate, the final one (after GBA when it ran).
  Eigen::VectorXd w_fit, w_lba, w_final;
  Pose T_final;
  // Confident pixels (C ≥ optimizer.min_confidence), and the final depth as it is written:
  // 0 where not confident or not positive.
  cv::Mat confident, depth;
  // The pixels whose final depth went into the TSDF with a positive weight (CV_8U): the
  // confident ones with "threshold" fusion, more with "confidence" or "support".
  cv::Mat fused;
};

// `depth` where `confident` (CV_8U) is set and the depth positive, else 0: the depth a keyframe
// is written and fused with (the paper's confidence masking; docs/design.md, "Fusion").
cv::Mat ConfidentDepth(const cv::Mat& depth, const cv::Mat& confident);

// Where a keyframe is (KeyframeState) and how the mapper did so far (Stats).
enum class KeyframeState { kUnknown, kWaitingForNetwork, kSkipped, kInWindow, kFinal };

class DenseMapper {
 public:
  struct Callbacks {
    // Just before keyframe `id`'s bases are fitted and it joins the window, on the thread
    // that calls Process or Finish: the moment to SetPose / SetMapPoints with the host's
    // latest estimate (optional).
    std::function<void(int64_t id)> before_fit;
    // Once per dense keyframe whose estimate is final, after it was fused (optional).
    std::function<void(const FinalKeyframe&)> on_final;
  };
  struct Stats {
    int keyframes = 0;        // accepted by AddKeyframe
    int skipped = 0;          // too few usable map points, or the fit failed
    int dense = 0;            // fitted and in the optimizer
    int finalized = 0;        // handed to on_final and fused
    int blocked = 0;          // AddKeyframe calls that waited for a full inference queue
    double blocked_seconds = 0;
    int marginalized = 0;
  };

  // `camera`: the host's camera (its images' size); `network_size`: the network's input (empty:
  // the camera's size); `predict` runs on the worker thread. Throws bbc::Error on invalid options.
  DenseMapper(const DenseMapperOptions& options, const PinholeCamera& camera, cv::Size network_size,
              InferenceWorker::PredictFunction predict, Callbacks callbacks = {});
  ~DenseMapper();
  DenseMapper(const DenseMapper&) = delete;
  DenseMapper& operator=(const DenseMapper&) = delete;

  // Queues the keyframe for the network (blocks only while the queue is full: Stats::blocked).
  // Returns false, and counts it skipped, when fewer than min_sparse_points of its map points
  // have a positive depth inside the image. Throws bbc::Error, with nothing changed, on an id
  // that is not larger than the previous one, an image of another size or type, a non-finite
  // pose or point, or a keyframe without map points.
  bool AddKeyframe(const HostKeyframe& keyframe);
  // Fits the keyframes whose bases arrived, in order, into the window (LBA when local_ba,
  // marginalization, fusion of those that leave). `block`: waits for every queued keyframe.
  // Returns the keyframes that became dense. A prediction that failed throws here.
  int Process(bool block = false);

  // The host's estimate after its own optimization. SetPose: a keyframe not yet fitted gets it
  // when it is; one in the window for the next solve; a final one throws. SetMapPoints adds or
  // updates the listed points (position and, when given, all their observations with their
  // sensor depths); others keep theirs.
  void SetPose(int64_t id, const Pose& T_cam_world);
  void SetMapPoints(const std::vector<HostMapPoint>& points);

  // Our own bundle adjustment over the window (LBA: weights; GBA: poses, weights and, with
  // points, map points; see slam/optimizer.h).
  SolveSummary LocalBundleAdjust();
  SolveSummary GlobalBundleAdjust(bool with_points);

  // The host's bundle adjustment: the window's depth-weight factors in its problem
  // (DepthWeightOptimizer::AddFactorsToProblem), over the host's pose blocks (keyframe id →
  // [t, q] of T_cam_world, pose_manifold.h) and point blocks (host point id → 3 doubles); a
  // null block is ours, held constant. After the host's solve, ReadHostBlocks takes its poses
  // and points as the current estimate (the weights were solved in place).
  using PoseBlockOf = std::function<double*(int64_t keyframe_id)>;
  using PointBlockOf = std::function<double*(int64_t point_id)>;
  int AddFactorsToProblem(ceres::Problem* problem, const PoseBlockOf& pose, const PointBlockOf& point);
  void ReadHostBlocks(const PoseBlockOf& pose, const PointBlockOf& point);

  // Waits for every queued keyframe, runs GBA with the map points when asked (its summary is
  // returned; "nothing to do" when not asked), and finalizes every dense keyframe.
  SolveSummary Finish(bool global_ba);

  // The current dense depth (the window's current weights) and confidence of a dense keyframe
  // that is not final yet, at the network's size; std::nullopt otherwise.
  std::optional<std::pair<cv::Mat, cv::Mat>> Depth(int64_t id) const;
  KeyframeState State(int64_t id) const;
  // The final depths fused so far (TSDF, mesh/mesh.h).
  Mesh ExtractMesh() const;

  const Stats& stats() const { return stats_; }
  // Seconds per stage ("inference" on the worker, "marginalization", "LBA", "fusion", "GBA").
  std::vector<std::pair<std::string, double>> Timings() const;
  const PinholeCamera& network_camera() const { return net_camera_; }
  cv::Size network_size() const { return net_size_; }
  const DepthWeightOptimizer& optimizer() const { return *optimizer_; }

 private:
  struct Record;
  struct Point;
  Eigen::Vector2d ToNetwork(const Eigen::Vector2d& uv) const;
  Point& PointAt(int64_t id, const Eigen::Vector3d& position);
  DepthWeightOptimizer::HostBlocks HostBlocksOf(const PoseBlockOf& pose, const PointBlockOf& point) const;
  void Release(Record& r, KeyframeState state);
  void Observe(int64_t keyframe_id, int64_t point_id, const Eigen::Vector2d& pixel, const Eigen::Vector3d& position,
               double depth);
  std::vector<MapPoint> OptimizerPoints() const;
  void Fit(Record& r);
  void FinalizeLeft();
  void Finalize(Record& r);
  Record* Find(int64_t id) const;

  DenseMapperOptions options_;
  PinholeCamera camera_, net_camera_;
  cv::Size image_size_, net_size_;
  Callbacks callbacks_;
  std::unique_ptr<StageTimes> clock_;
  std::unique_ptr<InferenceWorker> worker_;
  std::unique_ptr<DepthWeightOptimizer> optimizer_;
  std::unique_ptr<TsdfFusion> fusion_;
  std::vector<std::unique_ptr<Record>> records_;
  std::map<int64_t, Record*> by_id_;
  std::vector<Record*> pending_;
  // Host map points, in the order first seen (the optimizer knows them by that index).
  struct Point {
    int64_t id = 0;
    Eigen::Vector3d position;
    std::vector<std::pair<int64_t, Eigen::Vector2d>> observations;  // camera pixels
    std::vector<double> depths;  // the sensor's depth at each observation (0: none)
  };
  std::vector<Point> points_;
  std::map<int64_t, int> point_index_;
  int num_bases_ = 0;
  Stats stats_;
};

}  // namespace bbc
