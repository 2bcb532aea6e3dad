#pragma once

// DenseMapper: BBC-Net's dense mapping as a plug-in for a host SLAM system (docs/design.md,
// "The plug-in"; the paper's §4 and Fig. 2). The host keeps its own tracking, poses and map
// points and calls, per keyframe:
//
//   const Model model = Model::Open("model.onnx");              // runtime/model.h
//   DenseMapper mapper(DenseMapperOptions(), camera, model, {before_fit, on_final});
//   mapper.AddKeyframe({id, image, pose, observations});      // never waits unless the
//                                                              // inference queue is full
//   mapper.Process();        // fits the keyframes whose bases arrived (paper Eq. (4)–(6)),
//                            // adds them to the window, runs LBA, marginalizes, fuses
//   mapper.SetPose(id, pose) / mapper.SetMapPoints(points);  // after the host's own optimization
//   mapper.AddFactorsToProblem(&problem, blocks); ceres::Solve(...); mapper.ReadHostBlocks(blocks);
//                            // or: the weight factors in the host's own bundle adjustment
//   mapper.SetPoses(corrected, points);  // a loop closure: final keyframes are re-fused
//   mapper.RemoveKeyframe(id) / RemoveMapPoint(id) / MergeMapPoints(kept, merged);  // culling
//   mapper.Finish(/*global_ba=*/true);  // every keyframe's final depth, fused
//   mapper.ExtractMesh();
//
// The network runs on a worker thread (runtime/inference_worker.h): bases and confidence of
// a keyframe's grey image and the sparse depth of its map points, at the network's size.
// Everything is in that size's pixels of the undistorted pinhole camera inside; the host
// speaks in its own camera's pixels and pose convention (plugin/host_camera.h).
//
// Threads (the contract; docs/design.md, "The plug-in"):
//  - Host calls, from any thread, at any time, also while another thread is in Process:
//    AddKeyframe (one thread at a time; it waits only for room in the inference queue),
//    SetPose of a keyframe that is not final, SetMapPoints, RemoveMapPoint, MergeMapPoints,
//    State, stats, Timings, ExtractMesh, network_size / network_camera. They take a short
//    lock and never wait for a fit (ExtractMesh waits for a fusion in progress).
//  - Mapping calls, serialized among themselves (a second one waits for the first): Process,
//    Finish, LocalBundleAdjust, GlobalBundleAdjust, AddFactorsToProblem, ReadHostBlocks,
//    Depth, WindowIds, and the calls that touch final keyframes: SetPose of a final one,
//    SetPoses, RemoveKeyframe. Call them from one mapping thread (or the host's thread).
//  - Callbacks run on the thread of the mapping call that triggers them. Inside them the host
//    may make the host calls above and SetPose / SetPoses; a mapping call from a callback, or
//    AddKeyframe, throws bbc::Error.
//  - `optimizer()` reads the optimizer without a lock: only while no mapping call runs.
//
// Errors: invalid input throws bbc::Error before anything changes (the call is as if never
// made). A keyframe whose prediction or fit fails (the network throws, returns bases of the
// wrong size or non-finite values) is dropped — State kFailed, Stats::failed, nothing else
// changes — and reported once: the mapping call that met it does all its other work, then
// throws KeyframeDropped naming every keyframe it dropped. A callback that throws changes
// nothing the mapper does either (a keyframe whose on_final threw is final and fused); its
// exception is rethrown, after the call's work, by the call that ran it.
//
// Finish: every queued keyframe is fitted, GBA runs when asked, and every dense keyframe is
// final and fused. A second Finish returns the first one's summary and does nothing.
// After Finish, AddKeyframe and the bundle adjustments throw bbc::Error; Process returns 0;
// SetPose / SetPoses / RemoveKeyframe of final keyframes still re-fuse. A mapper destroyed
// without Finish drops every keyframe not final yet (a warning says how many).
//
// No LibTorch, no Open3D, no image files: BBCNet::plugin links the runtime, the factor
// library (Ceres) and the TSDF only.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/camera.h"
#include "common/check.h"
#include "common/options.h"
#include "common/pose.h"
#include "common/timer.h"
#include "fusion/fusion.h"
#include "plugin/host_camera.h"
#include "runtime/basis_depth.h"
#include "runtime/inference_worker.h"
#include "runtime/model.h"
#include "slam/optimizer.h"
#include "slam/pixel_selection.h"

namespace ceres {
class Problem;
}

namespace bbc {

struct DenseMapperOptions {
  // The defaults are configs/slam.yaml's plug-in keys (its slam.optimizer, slam.pixels,
  // slam.fusion sections and min_sparse_points, inference_queue, local_ba), one set of values:
  // plugin/dense_mapper_test.cc checks that the shipped file holds exactly these. Where they
  // differ from OptimizerOptions' and PixelSelectionOptions' own defaults (docs/design.md,
  // "SLAM integration", where each is measured):
  // - relative factors with σ = 0.3 m: with the optimizer's 0.05 m they outweigh the map
  //   points and the weights drift;
  // - reprojection σ = 0.15 px (network pixels) in GBA: the front end's tracks, re-tracked
  //   from the last keyframe, are that accurate; with 1 px the thousands of relative rows
  //   outweigh the few hundred reprojections and GBA's poses follow the network's depth errors;
  // - relative factors to the 2 most overlapping keyframes only: LBA costs less than with
  //   all pairs, with the same depth and trajectory (BENCHMARKS.md, "LBA with two neighbours");
  // - sensor depth σ = 1.5 mm at 1 m (× depth²), a Kinect's axial noise, for the views an
  //   RGB-D host gives a depth (HostObservation::depth, HostMapPoint::depths);
  // - the paper's confidence masking at C ≥ 0.5 (optimizer.min_confidence: the outputs, the
  //   fit points, the sparse factors and the relative factors of GBA and the marginalization),
  //   500 samples a keyframe drawn at any confidence (pixels.min_confidence 0);
  // - LBA's relative factors at any confidence and up to 1 m (optimizer.lba_min_confidence 0,
  //   lba_relative_gate 1), and after GBA the window's weights solved again with those rows
  //   (gba_weight_pass): the room the views' disagreement gives (docs/design.md, "The bases' room").
  DenseMapperOptions();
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

  // Not config keys (what a host chooses in code):
  // Keep each final keyframe's fused depth, weights and colours (about 12 bytes a network
  // pixel: 0.2 MB at 160×120) so that SetPose / SetPoses re-fuse it at a corrected pose and
  // RemoveKeyframe takes it out of the TSDF. Off: a final keyframe's pose cannot change.
  bool refusable = true;
  // FinalKeyframe::camera_depth: the final depth also at the camera's resolution.
  bool camera_resolution_depth = false;

  // The config keys above at the level they are visited at (`bbc slam` puts them under slam.).
  void Visit(OptionsVisitor& v);
  // "" when valid, else "<key> = value: must be …" (keys bare, nested ones as optimizer.<key>,
  // pixels.<key>, fusion.<key>: the holder adds its section, common/options.h).
  std::string Validate() const;
};

// A map point seen in a keyframe: the host's id, its pixel in the keyframe's image (the host's
// camera, distorted as its images are), and its world position as the host has it now.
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
  // T_cam_world; T_world_body when the camera has T_body_cam (plugin/host_camera.h).
  Pose pose;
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
// as handed to the on_final callback; everything at the network's size in the undistorted
// pinhole camera (DenseMapper::network_camera). Valid during the call only: its bases and
// images are freed after it.
struct FinalKeyframe {
  int64_t id = 0;
  // BGR and grey at the network's size; the sparse input depth (CV_32F, 0 = none) and its points.
  cv::Mat image, gray, sparse;
  std::vector<SparseDepthPoint> points;
  const BasisDepth* bases = nullptr;
  // The single-frame fit, the last LBA estimate, the final one (after GBA when it ran).
  Eigen::VectorXd w_fit, w_lba, w_final;
  // The final camera pose T_cam_world, and the same in the host's convention (T_world_body
  // when the camera has T_body_cam).
  Pose T_final, host_pose;
  // Confident pixels (C ≥ optimizer.min_confidence), and the final depth as it is written:
  // 0 where not confident or not positive.
  cv::Mat confident, depth;
  // With DenseMapperOptions::camera_resolution_depth: `depth` at the camera's size (nearest
  // neighbour, the undistorted pinhole camera of the host's intrinsics); else empty.
  cv::Mat camera_depth;
  // The pixels whose final depth went into the TSDF with a positive weight (CV_8U): the
  // confident ones with "threshold" fusion, more with "confidence" or "support".
  cv::Mat fused;
};

// `depth` where `confident` (CV_8U) is set and the depth positive, else 0: the depth a keyframe
// is written and fused with (the paper's confidence masking; docs/design.md, "Fusion").
cv::Mat ConfidentDepth(const cv::Mat& depth, const cv::Mat& confident);

// Where a keyframe is. kSkipped: too few usable map points, or its fit had too few points;
// kFailed: its prediction or fit failed (reported once by KeyframeDropped); kRemoved:
// RemoveKeyframe.
enum class KeyframeState { kUnknown, kWaitingForNetwork, kSkipped, kFailed, kInWindow, kFinal, kRemoved };
// "unknown", "waiting for the network", "skipped", "failed", "in the window", "final", "removed".
const char* KeyframeStateName(KeyframeState state);

// Thrown by a mapping call (Process, Finish) that dropped keyframes, after all its other work.
class KeyframeDropped : public Error {
 public:
  KeyframeDropped(std::vector<std::pair<int64_t, std::string>> dropped);
  // (keyframe id, why), in the order met.
  const std::vector<std::pair<int64_t, std::string>>& dropped() const { return dropped_; }

 private:
  std::vector<std::pair<int64_t, std::string>> dropped_;
};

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
    int skipped = 0;          // too few usable map points, or the fit had too few points
    int unconfident = 0;      // of those: enough points, too few confident (optimizer.min_confidence)
    int failed = 0;           // prediction or fit failed (dropped, KeyframeDropped)
    int dense = 0;            // fitted and in the optimizer
    int finalized = 0;        // handed to on_final and fused
    int refused = 0;          // final keyframes fused again at a new pose (SetPose, SetPoses)
    int removed = 0;          // RemoveKeyframe
    int blocked = 0;          // AddKeyframe calls that waited for a full inference queue
    double blocked_seconds = 0;
    int marginalized = 0;
  };

  // `camera`: the host's camera (its images' size, distortion, pose convention); `model`: the
  // network with its input size, stride and fit rule (runtime/model.h). Throws bbc::Error on
  // invalid options, camera or model input size.
  DenseMapper(const DenseMapperOptions& options, const HostCamera& camera, const Model& model, Callbacks callbacks = {});
  // Drops every keyframe not final (a warning counts them unless Finish ran); the network's
  // running prediction finishes first.
  ~DenseMapper();
  DenseMapper(const DenseMapper&) = delete;
  DenseMapper& operator=(const DenseMapper&) = delete;

  // Queues the keyframe for the network (blocks only while the queue is full: Stats::blocked).
  // Returns false, and counts it skipped, when fewer than min_sparse_points of its map points
  // have a positive depth inside the image. Throws bbc::Error, with nothing changed, on an id
  // that is not larger than the previous one, an image of another size or type, a non-finite
  // pose, a point that is not finite or more than 1e6 m away, a keyframe without map points,
  // a call after Finish or from a callback.
  bool AddKeyframe(const HostKeyframe& keyframe);
  // Fits the keyframes whose bases arrived, in order, into the window (LBA when local_ba,
  // marginalization, fusion of those that leave). `block`: waits for every queued keyframe.
  // Returns the keyframes that became dense. Throws KeyframeDropped after its work when a
  // prediction or fit failed (see the file comment).
  int Process(bool block = false);

  // The host's estimate (its pose convention). A keyframe waiting for the network gets the
  // pose at its fit; one in the window for the next solve; a final one is re-fused at it now
  // (its old observation taken out of the TSDF; refusable), the same for a skipped one's pose.
  // Throws bbc::Error for an unknown or removed keyframe, a non-finite pose, or a final one
  // without `refusable`.
  void SetPose(int64_t id, const Pose& pose);
  // A loop closure's corrected estimate: every listed keyframe as SetPose, and the listed map
  // points as SetMapPoints, in one call; the marginal prior's linearization point moves with
  // the window keyframes and points it holds (so that it does not pull them back to their
  // estimate before the correction; docs/design.md, "The plug-in"). Everything is checked
  // before anything changes.
  void SetPoses(const std::map<int64_t, Pose>& poses, const std::vector<HostMapPoint>& points = {});
  // Adds or updates the listed points (position and, when given, all their observations with
  // their sensor depths); others keep theirs.
  void SetMapPoints(const std::vector<HostMapPoint>& points);
  // Culling. RemoveKeyframe: a waiting keyframe's prediction is discarded, one in the window
  // leaves it without being fused (its blocks marginalized out of the marginal prior), a
  // final one is taken out of the TSDF (refusable); its observations leave every map point.
  // RemoveMapPoint: the point is observed nowhere any more (the optimizer keeps its index;
  // the host may add it again). MergeMapPoints: `merged`'s observations join `kept`'s (where
  // a keyframe sees both, kept's stays) and `merged` is removed. Throw bbc::Error for an
  // unknown id (nothing changed).
  void RemoveKeyframe(int64_t id);
  void RemoveMapPoint(int64_t id);
  void MergeMapPoints(int64_t kept, int64_t merged);

  // Our own bundle adjustment over the window (LBA: weights; GBA: poses, weights and, with
  // points, map points; see slam/optimizer.h). Throw bbc::Error after Finish.
  SolveSummary LocalBundleAdjust();
  SolveSummary GlobalBundleAdjust(bool with_points);

  // The host's bundle adjustment: the window's depth-weight factors in its problem
  // (DepthWeightOptimizer::AddFactorsToProblem), over the host's pose blocks (keyframe id →
  // [t, q] of T_cam_world, or of T_world_body when the camera has T_body_cam;
  // pose_manifold.h) and point blocks (host point id → 3 doubles); a null block is ours, held
  // constant. After the host's solve, ReadHostBlocks takes its poses and points as the current
  // estimate (the weights were solved in place). `marginal_prior` false leaves the mapper's
  // marginal prior out (loose coupling: a host that marginalizes itself would count the
  // reprojection information it holds twice). Throw bbc::Error after Finish.
  using PoseBlockOf = std::function<double*(int64_t keyframe_id)>;
  using PointBlockOf = std::function<double*(int64_t point_id)>;
  int AddFactorsToProblem(ceres::Problem* problem, const PoseBlockOf& pose, const PointBlockOf& point,
                          bool marginal_prior = true);
  void ReadHostBlocks(const PoseBlockOf& pose, const PointBlockOf& point);

  // Waits for every queued keyframe, runs GBA with the map points when asked (its summary is
  // returned; "nothing to do" when not asked), and finalizes every dense keyframe. Idempotent.
  SolveSummary Finish(bool global_ba);

  // The current dense depth (the window's current weights) and confidence of a dense keyframe
  // that is not final yet, at the network's size; std::nullopt otherwise.
  std::optional<std::pair<cv::Mat, cv::Mat>> Depth(int64_t id) const;
  KeyframeState State(int64_t id) const;
  // The window's keyframe ids, oldest first.
  std::vector<int64_t> WindowIds() const;
  // The final depths fused so far (TSDF, fusion/fusion.h).
  Mesh ExtractMesh() const;

  Stats stats() const;
  // Seconds per stage ("inference" on the worker, "marginalization", "LBA", "fusion", "GBA").
  std::vector<std::pair<std::string, double>> Timings() const;
  // The undistorted pinhole camera at the network's size, in which every output is.
  const PinholeCamera& network_camera() const { return net_camera_; }
  cv::Size network_size() const { return net_size_; }
  const Model& model() const { return model_; }
  // Without a lock: only while no mapping call runs (see the file comment).
  const DepthWeightOptimizer& optimizer() const { return *optimizer_; }

 private:
  struct Record;
  struct Point;
  // What a mapping call met, reported when it ends.
  struct Outcome;
  Eigen::Vector2d ToNetwork(const Eigen::Vector2d& uv) const;
  Pose ToCameraPose(const Pose& host_pose) const;
  Pose ToHostPose(const Pose& T_cam_world) const;
  Point& PointAt(int64_t id, const Eigen::Vector3d& position);
  DepthWeightOptimizer::HostBlocks HostBlocksOf(const PoseBlockOf& pose, const PointBlockOf& point, bool marginal_prior) const;
  void Release(Record& r, KeyframeState state);
  void Observe(int64_t keyframe_id, int64_t point_id, const Eigen::Vector2d& pixel, const Eigen::Vector3d& position,
               double depth);
  void Unobserve(int64_t keyframe_id);
  void CheckMapPoints(const std::vector<HostMapPoint>& points, const std::string& what) const;
  void StoreMapPoints(const std::vector<HostMapPoint>& points);
  std::vector<MapPoint> OptimizerPoints() const;
  void ApplyStagedPoses();
  int ProcessLocked(bool block, Outcome& outcome);
  void Fit(Record& r, Outcome& outcome);
  void FinalizeLeft(Outcome& outcome);
  void Finalize(Record& r, Outcome& outcome);
  void Refuse(Record& r, const Pose& T_cam_world);
  Record* Find(int64_t id) const;
  void CheckMappingCall(const char* what) const;
  void CheckNotFinished(const char* what) const;

  DenseMapperOptions options_;
  HostCamera host_camera_;
  Undistorter undistorter_;
  Model model_;
  PinholeCamera camera_, net_camera_;
  cv::Size image_size_, net_size_;
  Callbacks callbacks_;
  std::unique_ptr<StageTimes> clock_;
  std::unique_ptr<InferenceWorker> worker_;
  std::unique_ptr<DepthWeightOptimizer> optimizer_;
  std::unique_ptr<TsdfFusion> fusion_;

  // Lock order: add_mutex_ → mapping_mutex_ → fusion_mutex_ → mutex_.
  // One AddKeyframe at a time (and Finish waits for one in flight).
  std::mutex add_mutex_;
  // The mapping calls (recursive: a callback's SetPose of a final keyframe re-fuses in place).
  mutable std::recursive_mutex mapping_mutex_;
  // The TSDF.
  mutable std::mutex fusion_mutex_;
  // Everything below; held briefly, never across the network, a solve or a callback.
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<Record>> records_;
  std::map<int64_t, Record*> by_id_;
  std::vector<Record*> pending_;
  // Host map points, in the order first seen (the optimizer knows them by that index).
  struct Point {
    int64_t id = 0;
    Eigen::Vector3d position;
    std::vector<std::pair<int64_t, Eigen::Vector2d>> observations;  // undistorted camera pixels
    std::vector<double> depths;  // the sensor's depth at each observation (0: none)
  };
  std::vector<Point> points_;
  std::map<int64_t, int> point_index_;
  int num_bases_ = 0;
  Stats stats_;
  bool finished_ = false;
  SolveSummary finish_summary_;
};

}  // namespace bbc
