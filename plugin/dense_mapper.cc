// DenseMapper (plugin/dense_mapper.h; docs/design.md, "The plug-in"): host keyframes in, the
// network on its worker thread, the single-frame fit (paper Eq. (4)–(6)), the window's LBA
// and marginalization (slam/optimizer.h), the final depths fused into the TSDF, and the
// host's corrections (loop closures, culling) applied to all of them.

#include "plugin/dense_mapper.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "common/check.h"
#include "common/logging.h"
#include "common/network_input.h"
#include "common/timer.h"

namespace bbc {

DenseMapperOptions::DenseMapperOptions() {
  optimizer.relative_sigma = 0.3;
  optimizer.reprojection_sigma_px = 0.15;
  optimizer.max_neighbours = 2;
  optimizer.sensor_depth_sigma = 0.0015;
  optimizer.min_confidence = 0.5;
  // The relative factors also where the network is unsure (docs/design.md, "The bases' room").
  optimizer.lba_min_confidence = 0.0;
  optimizer.lba_relative_gate = 1.0;
  optimizer.gba_weight_pass = true;
  pixels.target_count = 500;
  pixels.min_confidence = 0.0;
}

void DenseMapperOptions::Visit(OptionsVisitor& v) {
  v.Section("optimizer", optimizer);
  v.Section("pixels", pixels);
  v.Section("fusion", fusion);
  v.Field("min_sparse_points", min_sparse_points);
  v.Field("inference_queue", inference_queue);
  v.Field("local_ba", local_ba);
}

std::string DenseMapperOptions::Validate() const {
  return Validator("")
      .Section("optimizer", optimizer.Validate())
      .Section("pixels", pixels.Validate())
      .Section("fusion", fusion.Validate())
      .InRange("min_sparse_points", min_sparse_points, 1, 100000)
      .InRange("inference_queue", inference_queue, 1, 64)
      .message();
}

cv::Mat ConfidentDepth(const cv::Mat& depth, const cv::Mat& confident) {
  cv::Mat out = cv::max(depth, 0);
  out.setTo(0, confident == 0);
  return out;
}

const char* KeyframeStateName(KeyframeState state) {
  switch (state) {
    case KeyframeState::kUnknown: return "unknown";
    case KeyframeState::kWaitingForNetwork: return "waiting for the network";
    case KeyframeState::kSkipped: return "skipped";
    case KeyframeState::kFailed: return "failed";
    case KeyframeState::kInWindow: return "in the window";
    case KeyframeState::kFinal: return "final";
    case KeyframeState::kRemoved: return "removed";
  }
  return "unknown";
}

namespace {

std::string DroppedMessage(const std::vector<std::pair<int64_t, std::string>>& dropped) {
  std::string out = dropped.size() == 1 ? "keyframe " : std::to_string(dropped.size()) + " keyframes dropped: keyframe ";
  out += std::to_string(dropped.front().first) + ": " + dropped.front().second;
  if (dropped.size() == 1) return out + " (dropped; the mapper goes on)";
  for (size_t i = 1; i < dropped.size(); ++i) out += "; keyframe " + std::to_string(dropped[i].first) + ": " + dropped[i].second;
  return out + " (the mapper goes on)";
}

// Throws, naming `what` (the keyframe or call) and the map point, unless `depth` is a sensor
// depth a host may hand over: finite and >= 0 (0: none).
void CheckSensorDepth(const std::string& what, int64_t point_id, double depth) {
  if (!(depth >= 0 && std::isfinite(depth))) {
    BBC_THROW() << what << ": map point " << point_id << ": sensor depth " << depth << " (must be >= 0; 0: none)";
  }
}

// The farthest a map point may be from the world origin (metres): beyond, its depth is not a
// float the network can take (1e39 m is finite as a double, +inf as a float).
constexpr double kMaxPointDistance = 1e6;

void CheckPosition(const std::string& what, int64_t point_id, const Eigen::Vector3d& position) {
  if (!position.allFinite() || position.norm() > kMaxPointDistance) {
    BBC_THROW() << what << ": map point " << point_id << " at (" << position.x() << ", " << position.y() << ", " << position.z()
                << "): positions must be finite and within 1e6 m of the origin";
  }
}

// The mappers whose callback runs on this thread (innermost last).
thread_local std::vector<const void*> t_in_callback;

// Runs a host callback with `mapper` marked as in one; its exception is kept in `error`
// (the first one) instead of leaving the mapper mid-way.
template <class F>
void RunCallback(const void* mapper, std::exception_ptr& error, F&& call) {
  t_in_callback.push_back(mapper);
  try {
    call();
  } catch (...) {
    if (!error) error = std::current_exception();
  }
  t_in_callback.pop_back();
}

// The message of whatever a prediction, fit or callback threw.
std::string WhatOf(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "an exception that is not a std::exception";
  }
}

}  // namespace

KeyframeDropped::KeyframeDropped(std::vector<std::pair<int64_t, std::string>> dropped)
    : Error(DroppedMessage(dropped)), dropped_(std::move(dropped)) {}

struct DenseMapper::Record {
  int64_t id = 0;
  KeyframeState state = KeyframeState::kUnknown;
  // The camera pose the fit starts from (the host's latest, SetPose), and whether SetPose
  // changed it since the optimizer last took it.
  Pose T_cam_world;
  bool pose_staged = false;
  cv::Mat image, gray, sparse;
  std::vector<SparseDepthPoint> points;
  std::unique_ptr<BasisDepth> bases;
  Eigen::VectorXd w_fit, w_lba, w_final;
  Pose T_final;
  // What went into the TSDF (refusable): the colours, depth and weights (empty: 1) at T_final.
  cv::Mat fused_image, fused_depth, fused_weight;
};

// What a mapping call met: keyframes dropped, and the first exception of a callback.
struct DenseMapper::Outcome {
  std::vector<std::pair<int64_t, std::string>> dropped;
  std::exception_ptr callback_error;
  // Throws what was met (the callback's own exception first: it is the host's).
  void Report() const {
    if (callback_error) std::rethrow_exception(callback_error);
    if (!dropped.empty()) throw KeyframeDropped(dropped);
  }
};

DenseMapper::DenseMapper(const DenseMapperOptions& options, const HostCamera& camera, const Model& model, Callbacks callbacks)
    : options_(options),
      host_camera_(camera),
      undistorter_(camera),
      model_(model),
      callbacks_(std::move(callbacks)),
      clock_(std::make_unique<StageTimes>()) {
  const std::string invalid = options.Validate();
  if (!invalid.empty()) throw Error("DenseMapperOptions: " + invalid);
  camera_ = camera.intrinsics;
  image_size_ = cv::Size(camera_.width(), camera_.height());
  net_size_ = model.InputSize(image_size_);
  net_camera_ = camera_.Resized(net_size_.width, net_size_.height);
  StageTimes* clock = clock_.get();
  worker_ = std::make_unique<InferenceWorker>(
      [clock, predict = model.predict()](int64_t id, const cv::Mat& gray, const cv::Mat& sparse) {
        Timer t;
        BasisDepth out = predict(id, gray, sparse);
        clock->Add("inference", t.ElapsedSeconds());
        return out;
      },
      static_cast<size_t>(options.inference_queue));
  optimizer_ = std::make_unique<DepthWeightOptimizer>(options.optimizer);
  fusion_ = std::make_unique<TsdfFusion>(options.fusion);
}

DenseMapper::~DenseMapper() {
  // The worker first: its thread may still be running the network.
  worker_.reset();
  int dropped = 0;
  for (const auto& r : records_) dropped += r->state == KeyframeState::kWaitingForNetwork || r->state == KeyframeState::kInWindow;
  if (dropped > 0 && !finished_) {
    LogWarning("DenseMapper: destroyed without Finish: " + std::to_string(dropped) +
               " keyframe(s) not final were dropped (never fused)");
  }
}

// An (undistorted) image pixel in the network's input (pixel centres map as PinholeCamera::Resized's).
Eigen::Vector2d DenseMapper::ToNetwork(const Eigen::Vector2d& uv) const {
  const double sx = static_cast<double>(net_size_.width) / image_size_.width;
  const double sy = static_cast<double>(net_size_.height) / image_size_.height;
  return Eigen::Vector2d((uv.x() + 0.5) * sx - 0.5, (uv.y() + 0.5) * sy - 0.5);
}

// T_cam_world = (T_world_body · T_body_cam)⁻¹ for a body-pose host, else the pose itself.
Pose DenseMapper::ToCameraPose(const Pose& host_pose) const {
  if (!host_camera_.T_body_cam) return host_pose;
  return (host_pose * *host_camera_.T_body_cam).Inverse();
}

Pose DenseMapper::ToHostPose(const Pose& T_cam_world) const {
  if (!host_camera_.T_body_cam) return T_cam_world;
  return T_cam_world.Inverse() * host_camera_.T_body_cam->Inverse();
}

DenseMapper::Record* DenseMapper::Find(int64_t id) const {
  const auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : it->second;
}

KeyframeState DenseMapper::State(int64_t id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const Record* r = Find(id);
  return r ? r->state : KeyframeState::kUnknown;
}

DenseMapper::Stats DenseMapper::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

// Mapping calls may not run from a callback (the call that runs the callback is mid-way).
void DenseMapper::CheckMappingCall(const char* what) const {
  if (std::find(t_in_callback.begin(), t_in_callback.end(), this) != t_in_callback.end()) {
    BBC_THROW() << "DenseMapper::" << what << ": not from a callback (before_fit, on_final)";
  }
}

void DenseMapper::CheckNotFinished(const char* what) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) BBC_THROW() << "DenseMapper::" << what << ": the mapper is finished (Finish ran; every keyframe is final)";
}

// Host point `id` at `position`, appended (the optimizer's next index) when new. Under mutex_.
DenseMapper::Point& DenseMapper::PointAt(int64_t id, const Eigen::Vector3d& position) {
  auto it = point_index_.find(id);
  if (it == point_index_.end()) {
    it = point_index_.emplace(id, static_cast<int>(points_.size())).first;
    points_.push_back({id, position, {}, {}});
  }
  Point& p = points_[static_cast<size_t>(it->second)];
  p.position = position;
  return p;
}

// Under mutex_.
void DenseMapper::Observe(int64_t keyframe_id, int64_t point_id, const Eigen::Vector2d& pixel, const Eigen::Vector3d& position,
                          double depth) {
  Point& p = PointAt(point_id, position);
  const auto seen = std::find_if(p.observations.begin(), p.observations.end(),
                                 [&](const auto& o) { return o.first == keyframe_id; });
  if (seen == p.observations.end()) {
    p.observations.emplace_back(keyframe_id, pixel);
    p.depths.push_back(depth);
  } else {
    seen->second = pixel;
    p.depths[static_cast<size_t>(seen - p.observations.begin())] = depth;
  }
}

// Every map point forgets keyframe `keyframe_id`. Under mutex_.
void DenseMapper::Unobserve(int64_t keyframe_id) {
  for (Point& p : points_) {
    for (size_t k = p.observations.size(); k-- > 0;) {
      if (p.observations[k].first != keyframe_id) continue;
      p.observations.erase(p.observations.begin() + static_cast<std::ptrdiff_t>(k));
      p.depths.erase(p.depths.begin() + static_cast<std::ptrdiff_t>(k));
    }
  }
}

bool DenseMapper::AddKeyframe(const HostKeyframe& keyframe) {
  CheckMappingCall("AddKeyframe");
  std::lock_guard<std::mutex> adding(add_mutex_);
  const std::string what = "keyframe " + std::to_string(keyframe.id);
  // Everything is checked before anything changes.
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) BBC_THROW() << what << ": the mapper is finished (Finish ran); keyframes cannot be added any more";
    if (!records_.empty() && keyframe.id <= records_.back()->id) {
      BBC_THROW() << what << ": keyframe ids must increase (the previous one was " << records_.back()->id << ")";
    }
  }
  if (keyframe.image.empty() || keyframe.image.depth() != CV_8U ||
      (keyframe.image.channels() != 1 && keyframe.image.channels() != 3)) {
    BBC_THROW() << what << ": the image must be 8-bit grey or BGR";
  }
  if (keyframe.image.size() != image_size_) {
    BBC_THROW() << what << ": the image is " << keyframe.image.cols << "x" << keyframe.image.rows << ", the camera "
                << image_size_.width << "x" << image_size_.height;
  }
  if (!keyframe.pose.IsFinite()) BBC_THROW() << what << ": the pose is not finite";
  if (keyframe.observations.empty()) BBC_THROW() << what << ": no map points observed (the fit needs their depths)";
  for (const HostObservation& o : keyframe.observations) {
    if (!o.pixel.allFinite()) BBC_THROW() << what << ": map point " << o.point_id << " has a non-finite pixel";
    CheckPosition(what, o.point_id, o.position);
    CheckSensorDepth(what, o.point_id, o.depth);
  }

  // The keyframe at the network's size, in the undistorted camera.
  auto r = std::make_unique<Record>();
  r->id = keyframe.id;
  r->T_cam_world = ToCameraPose(keyframe.pose);
  const cv::Mat image = undistorter_.UndistortImage(keyframe.image);
  const cv::Mat gray = ToGray(image);
  cv::Mat bgr = image;
  if (bgr.channels() == 1) cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  cv::resize(bgr, r->image, net_size_, 0, 0, cv::INTER_AREA);
  cv::resize(gray, r->gray, net_size_, 0, 0, cv::INTER_AREA);
  // The sparse input: the depths of the map points this keyframe observes.
  r->sparse = cv::Mat::zeros(net_size_, CV_32F);
  std::vector<std::pair<const HostObservation*, Eigen::Vector2d>> views;
  for (const HostObservation& o : keyframe.observations) {
    const std::optional<Eigen::Vector2d> uv = undistorter_.UndistortPixel(o.pixel);
    if (!uv) continue;  // outside the lens model: no view
    views.emplace_back(&o, *uv);
    const double z = (r->T_cam_world * o.position).z();
    const Eigen::Vector2d p = ToNetwork(*uv);
    const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
    if (!(z > 0) || x < 0 || y < 0 || x >= net_size_.width || y >= net_size_.height) continue;
    if (!undistorter_.identity() && !undistorter_.valid().at<uint8_t>(static_cast<int>(std::lround(uv->y())),
                                                                       static_cast<int>(std::lround(uv->x())))) {
      continue;
    }
    if (r->sparse.at<float>(y, x) > 0) continue;  // first point wins, as in training
    r->sparse.at<float>(y, x) = static_cast<float>(z);
    r->points.push_back({static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
  }

  Record& record = *r;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [o, uv] : views) Observe(keyframe.id, o->point_id, uv, o->position, o->depth);
    ++stats_.keyframes;
    by_id_[r->id] = r.get();
    records_.push_back(std::move(r));
    if (static_cast<int>(record.points.size()) < options_.min_sparse_points) {
      Release(record, KeyframeState::kSkipped);
      ++stats_.skipped;
      return false;
    }
    record.state = KeyframeState::kWaitingForNetwork;
  }
  Timer t;
  bool blocked = false;
  try {
    if (!worker_->TrySubmit(record.id, record.gray, record.sparse)) {
      blocked = true;
      worker_->Submit(record.id, record.gray, record.sparse);  // waits for room in the queue
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(mutex_);
    Release(record, KeyframeState::kFailed);
    ++stats_.failed;
    throw;
  }
  const double waited = t.ElapsedSeconds();
  clock_->Add("waiting for the network", waited);
  std::lock_guard<std::mutex> lock(mutex_);
  if (blocked) {
    ++stats_.blocked;
    stats_.blocked_seconds += waited;
  }
  pending_.push_back(&record);
  return true;
}

void DenseMapper::SetPose(int64_t id, const Pose& pose) {
  if (!pose.IsFinite()) BBC_THROW() << "SetPose: keyframe " << id << ": the pose is not finite";
  const Pose T = ToCameraPose(pose);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Record* r = Find(id);
    if (!r) BBC_THROW() << "SetPose: no keyframe " << id;
    if (r->state == KeyframeState::kRemoved) BBC_THROW() << "SetPose: keyframe " << id << " was removed";
    if (r->state != KeyframeState::kFinal) {
      r->T_cam_world = T;
      r->pose_staged = r->state == KeyframeState::kInWindow || r->state == KeyframeState::kWaitingForNetwork;
      return;
    }
    if (!options_.refusable) {
      BBC_THROW() << "SetPose: keyframe " << id << " is final (fused) already, and DenseMapperOptions::refusable is off";
    }
  }
  // A final keyframe: fused again at the new pose (its state cannot change but by a mapping
  // call, which this one waits for).
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  Record* r;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    r = Find(id);
    if (r->state != KeyframeState::kFinal) BBC_THROW() << "SetPose: keyframe " << id << " was removed";
  }
  Refuse(*r, T);
}

// Staged poses of window keyframes into the optimizer (a waiting one's is read at its fit).
// On the mapping thread.
void DenseMapper::ApplyStagedPoses() {
  std::vector<std::pair<int64_t, Pose>> staged;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& r : records_) {
      if (!r->pose_staged || r->state != KeyframeState::kInWindow) continue;
      staged.emplace_back(r->id, r->T_cam_world);
      r->pose_staged = false;
    }
  }
  for (const auto& [id, T] : staged) optimizer_->SetPose(id, T);
}

void DenseMapper::CheckMapPoints(const std::vector<HostMapPoint>& points, const std::string& what) const {
  for (const HostMapPoint& p : points) {
    CheckPosition(what, p.id, p.position);
    if (!p.depths.empty() && p.depths.size() != p.observations.size()) {
      BBC_THROW() << what << ": map point " << p.id << ": " << p.depths.size() << " sensor depths for " << p.observations.size()
                  << " observations";
    }
    for (const auto& o : p.observations) {
      if (!o.second.allFinite()) BBC_THROW() << what << ": map point " << p.id << ": a non-finite pixel";
    }
    for (double d : p.depths) CheckSensorDepth(what, p.id, d);
  }
}

// Under mutex_; checked by CheckMapPoints.
void DenseMapper::StoreMapPoints(const std::vector<HostMapPoint>& points) {
  for (const HostMapPoint& p : points) {
    Point& q = PointAt(p.id, p.position);
    if (p.observations.empty()) continue;
    q.observations.clear();
    q.depths.clear();
    for (size_t k = 0; k < p.observations.size(); ++k) {
      const std::optional<Eigen::Vector2d> uv = undistorter_.UndistortPixel(p.observations[k].second);
      if (!uv) continue;
      q.observations.emplace_back(p.observations[k].first, *uv);
      q.depths.push_back(p.depths.empty() ? 0.0 : p.depths[k]);
    }
  }
}

void DenseMapper::SetMapPoints(const std::vector<HostMapPoint>& points) {
  CheckMapPoints(points, "SetMapPoints");
  std::lock_guard<std::mutex> lock(mutex_);
  StoreMapPoints(points);
}

void DenseMapper::SetPoses(const std::map<int64_t, Pose>& poses, const std::vector<HostMapPoint>& points) {
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  CheckMapPoints(points, "SetPoses");
  std::map<int64_t, Pose> camera_poses, window;
  std::map<int, Eigen::Vector3d> moved_points;
  std::vector<Record*> finals;
  bool finished;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [id, pose] : poses) {
      const Record* r = Find(id);
      if (!r) BBC_THROW() << "SetPoses: no keyframe " << id;
      if (r->state == KeyframeState::kRemoved) BBC_THROW() << "SetPoses: keyframe " << id << " was removed";
      if (!pose.IsFinite()) BBC_THROW() << "SetPoses: keyframe " << id << ": the pose is not finite";
      if (r->state == KeyframeState::kFinal && !options_.refusable) {
        BBC_THROW() << "SetPoses: keyframe " << id << " is final (fused) already, and DenseMapperOptions::refusable is off";
      }
    }
    for (const auto& [id, pose] : poses) {
      Record* r = Find(id);
      const Pose T = ToCameraPose(pose);
      if (r->state == KeyframeState::kFinal) {
        finals.push_back(r);
        camera_poses[id] = T;
        continue;
      }
      r->T_cam_world = T;
      r->pose_staged = false;
      if (r->state == KeyframeState::kInWindow) window[id] = T;
    }
    StoreMapPoints(points);
    for (const HostMapPoint& p : points) moved_points[point_index_.at(p.id)] = p.position;
    finished = finished_;
  }
  // The window and its marginal prior move together (DepthWeightOptimizer::Correct).
  if (!finished) optimizer_->Correct(window, moved_points);
  for (Record* r : finals) Refuse(*r, camera_poses.at(r->id));
}

// Takes a final keyframe's observation out of the TSDF and fuses it at T_cam_world. On the
// mapping thread.
void DenseMapper::Refuse(Record& r, const Pose& T_cam_world) {
  Timer t;
  {
    std::lock_guard<std::mutex> fusing(fusion_mutex_);
    if (!r.fused_depth.empty()) {
      fusion_->Deintegrate(r.fused_image, r.fused_depth, net_camera_, r.T_final, r.fused_weight);
      fusion_->Integrate(r.fused_image, r.fused_depth, net_camera_, T_cam_world, r.fused_weight);
    }
  }
  clock_->Add("fusion", t.ElapsedSeconds());
  std::lock_guard<std::mutex> lock(mutex_);
  r.T_final = T_cam_world;
  r.T_cam_world = T_cam_world;
  ++stats_.refused;
}

void DenseMapper::RemoveKeyframe(int64_t id) {
  CheckMappingCall("RemoveKeyframe");
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  KeyframeState state;
  Record* r;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    r = Find(id);
    if (!r) BBC_THROW() << "RemoveKeyframe: no keyframe " << id;
    state = r->state;
    if (state == KeyframeState::kRemoved) BBC_THROW() << "RemoveKeyframe: keyframe " << id << " was removed already";
    if (state == KeyframeState::kFinal && !options_.refusable) {
      BBC_THROW() << "RemoveKeyframe: keyframe " << id << " is fused already, and DenseMapperOptions::refusable is off";
    }
  }
  if (state == KeyframeState::kInWindow) optimizer_->RemoveKeyframe(id);
  if (state == KeyframeState::kFinal) {
    std::lock_guard<std::mutex> fusing(fusion_mutex_);
    if (!r->fused_depth.empty()) fusion_->Deintegrate(r->fused_image, r->fused_depth, net_camera_, r->T_final, r->fused_weight);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  // A waiting keyframe stays in pending_ until its prediction arrives (Process discards it).
  Release(*r, KeyframeState::kRemoved);
  r->fused_image.release();
  r->fused_depth.release();
  r->fused_weight.release();
  Unobserve(id);
  ++stats_.removed;
}

void DenseMapper::RemoveMapPoint(int64_t id) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = point_index_.find(id);
  if (it == point_index_.end()) BBC_THROW() << "RemoveMapPoint: no map point " << id;
  Point& p = points_[static_cast<size_t>(it->second)];
  p.observations.clear();
  p.depths.clear();
}

void DenseMapper::MergeMapPoints(int64_t kept, int64_t merged) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto a = point_index_.find(kept), b = point_index_.find(merged);
  if (a == point_index_.end()) BBC_THROW() << "MergeMapPoints: no map point " << kept;
  if (b == point_index_.end()) BBC_THROW() << "MergeMapPoints: no map point " << merged;
  if (kept == merged) return;
  Point& p = points_[static_cast<size_t>(a->second)];
  Point& q = points_[static_cast<size_t>(b->second)];
  for (size_t k = 0; k < q.observations.size(); ++k) {
    const int64_t keyframe = q.observations[k].first;
    const bool seen = std::any_of(p.observations.begin(), p.observations.end(), [&](const auto& o) { return o.first == keyframe; });
    if (seen) continue;
    p.observations.push_back(q.observations[k]);
    p.depths.push_back(q.depths[k]);
  }
  q.observations.clear();
  q.depths.clear();
}

// The host's points as the optimizer knows them: by first-seen index, observations in network
// pixels. Under mutex_.
std::vector<MapPoint> DenseMapper::OptimizerPoints() const {
  std::vector<MapPoint> out;
  out.reserve(points_.size());
  for (const Point& p : points_) {
    MapPoint m;
    m.position = p.position;
    for (const auto& [kf, uv] : p.observations) m.observations.emplace_back(kf, ToNetwork(uv));
    if (std::any_of(p.depths.begin(), p.depths.end(), [](double d) { return d > 0; })) m.depths = p.depths;
    out.push_back(std::move(m));
  }
  return out;
}

// A keyframe whose bases arrived: the single-frame fit, into the window, LBA. Throws when the
// bases are unusable (the caller drops the keyframe). On the mapping thread.
void DenseMapper::Fit(Record& r, Outcome& outcome) {
  const BasisDepth& b = *r.bases;
  if (!(b.size() == net_size_)) {
    BBC_THROW() << "the network returned " << b.size().width << "x" << b.size().height << " bases for a " << net_size_.width << "x"
                << net_size_.height << " input (a model of another stride?)";
  }
  if (b.num_bases() < 1) BBC_THROW() << "the network returned no bases";
  const int expected = num_bases_ > 0 ? num_bases_ : model_.spec().num_bases;
  if (expected > 0 && b.num_bases() != expected) {
    BBC_THROW() << "the network returned " << b.num_bases() << " bases, " << (num_bases_ > 0 ? "earlier keyframes " : "the model ")
                << expected;
  }
  for (const cv::Mat& basis : b.bases) {
    if (basis.type() != CV_32FC1 || basis.size() != net_size_) BBC_THROW() << "the network returned bases of mixed sizes or types";
    if (!cv::checkRange(basis)) BBC_THROW() << "the network returned non-finite bases";
  }
  if (b.has_confidence() && (b.confidence.type() != CV_32FC1 || b.confidence.size() != net_size_)) {
    BBC_THROW() << "the network returned a confidence of another size or type than its bases";
  }
  if (b.has_confidence() && !cv::checkRange(b.confidence)) BBC_THROW() << "the network returned a non-finite confidence";
  if (callbacks_.before_fit) RunCallback(this, outcome.callback_error, [&] { callbacks_.before_fit(r.id); });
  if (num_bases_ == 0) num_bases_ = b.num_bases();
  const auto skip = [&] {
    std::lock_guard<std::mutex> lock(mutex_);
    Release(r, KeyframeState::kSkipped);
    ++stats_.skipped;
  };
  WeightFitOptions fit(model_.spec().fit);
  fit.min_confidence = options_.optimizer.min_confidence;
  WeightFit w;
  try {
    w = FitWeights(b, r.points, fit);
  } catch (const Error& e) {
    LogWarning("keyframe " + std::to_string(r.id) + ": no dense depth (" + e.what() + ")");
    skip();
    return;
  }
  const int needed = std::max(options_.min_sparse_points, num_bases_);
  if (w.used < needed) {
    if (static_cast<int>(r.points.size()) >= needed) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.unconfident;  // enough points; the confidence gate (or the bases) dropped them
    }
    skip();
    return;
  }
  if (!w.weights.allFinite()) BBC_THROW() << "the single-frame fit gave non-finite weights";
  Keyframe k;
  k.id = r.id;
  k.basis_depth = r.bases.get();
  k.camera = net_camera_;
  k.weights = w.weights;
  PixelSelectionOptions pixels = options_.pixels;
  pixels.seed = static_cast<uint64_t>(r.id);
  for (const Eigen::Vector2i& p : SelectPixels(r.gray, pixels, b.confidence)) k.samples.emplace_back(p.cast<double>());
  std::vector<MapPoint> points;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    r.w_fit = w.weights;
    k.T_cam_world = r.T_cam_world;
    r.pose_staged = false;
    points = OptimizerPoints();
  }
  ApplyStagedPoses();
  Timer t;
  optimizer_->SetMapPoints(std::move(points));
  optimizer_->AddKeyframe(k);
  clock_->Add("marginalization", t.ElapsedSeconds());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    r.state = KeyframeState::kInWindow;
    ++stats_.dense;
    stats_.marginalized = optimizer_->num_marginalized();
  }
  if (options_.local_ba) {
    t.Restart();
    const SolveSummary s = optimizer_->LocalBundleAdjust();
    clock_->Add("LBA", t.ElapsedSeconds());
    if (!s.ok && s.termination != "nothing to do") LogWarning("keyframe " + std::to_string(r.id) + ": LBA " + s.message);
  }
  FinalizeLeft(outcome);
}

// With marginalization, a keyframe that left the window is never solved again.
void DenseMapper::FinalizeLeft(Outcome& outcome) {
  if (!options_.optimizer.marginalize) return;
  const std::vector<int64_t> window = optimizer_->window_ids();
  std::vector<Record*> left;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& r : records_) {
      if (r->state == KeyframeState::kInWindow && !std::count(window.begin(), window.end(), r->id)) left.push_back(r.get());
    }
  }
  for (Record* r : left) {
    const Keyframe& k = optimizer_->keyframe(r->id);
    r->w_lba = k.weights;
    r->w_final = k.weights;
    r->T_final = k.T_cam_world;
    Finalize(*r, outcome);
  }
}

// A keyframe done with (skipped, failed, final or removed): only its id, state and poses stay.
// Under mutex_.
void DenseMapper::Release(Record& r, KeyframeState state) {
  r.state = state;
  r.bases.reset();
  r.image.release();
  r.gray.release();
  r.sparse.release();
  r.points.clear();
}

// The final depth: masked, fused at the final pose, handed to on_final; bases and images freed.
void DenseMapper::Finalize(Record& r, Outcome& outcome) {
  const BasisDepth& b = *r.bases;
  FinalKeyframe f;
  f.id = r.id;
  f.image = r.image;
  f.gray = r.gray;
  f.sparse = r.sparse;
  f.points = r.points;
  f.bases = r.bases.get();
  f.w_fit = r.w_fit;
  f.w_lba = r.w_lba;
  f.w_final = r.w_final;
  f.T_final = r.T_final;
  f.host_pose = ToHostPose(r.T_final);
  f.confident = b.ConfidenceMask(options_.optimizer.min_confidence);
  const cv::Mat depth = cv::max(b.Depth(r.w_final), 0);
  f.depth = ConfidentDepth(depth, f.confident);
  if (options_.camera_resolution_depth) cv::resize(f.depth, f.camera_depth, image_size_, 0, 0, cv::INTER_NEAREST);
  Timer t;
  cv::Mat fused_depth, fused_weight;
  const FusionOptions::Weighting weighting = options_.fusion.WeightingMode();
  if (weighting != FusionOptions::Weighting::kThreshold && b.has_confidence()) {
    // Every pixel, weighted by its confidence (FusionOptions::weighting) or, for "support",
    // the confident ones with weight 1 and the others by confidence and distance to the fit's
    // points.
    cv::Mat weight = cv::min(b.confidence, 1.0);
    if (weighting == FusionOptions::Weighting::kSupport) {
      cv::Mat distance, falloff;
      // The fit's points: the map points at confident pixels (FitWeightsToPoints' gate).
      const cv::Mat fitted = (r.sparse > 0) & f.confident;
      cv::distanceTransform(~fitted, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
      const double s = options_.fusion.support_px;
      cv::exp(distance.mul(distance) * (-0.5 / (s * s)), falloff);
      weight = weight.mul(falloff);
      weight.setTo(1.0, f.confident);  // the confident pixels as "threshold" fuses them
    }
    weight.setTo(0, weight < options_.fusion.min_weight);
    f.fused = (weight > 0) & (depth > 0);
    fused_depth = depth;
    fused_weight = weight;
  } else {
    f.fused = f.depth > 0;
    fused_depth = f.depth;
  }
  {
    std::lock_guard<std::mutex> fusing(fusion_mutex_);
    fusion_->Integrate(r.image, fused_depth, net_camera_, r.T_final, fused_weight);
  }
  clock_->Add("fusion", t.ElapsedSeconds());
  {
    // Final before the host hears of it: whatever on_final does, the keyframe is handed over once.
    std::lock_guard<std::mutex> lock(mutex_);
    r.state = KeyframeState::kFinal;
    ++stats_.finalized;
    if (options_.refusable) {
      r.fused_image = r.image;
      r.fused_depth = fused_depth;
      r.fused_weight = fused_weight;
    }
  }
  if (callbacks_.on_final) RunCallback(this, outcome.callback_error, [&] { callbacks_.on_final(f); });
  std::lock_guard<std::mutex> lock(mutex_);
  Release(r, KeyframeState::kFinal);
}

int DenseMapper::ProcessLocked(bool block, Outcome& outcome) {
  ApplyStagedPoses();
  int dense = 0;
  for (;;) {
    Record* r;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (pending_.empty()) break;
      r = pending_.front();
    }
    std::optional<BasisDepth> b;
    std::exception_ptr error;
    try {
      b = block ? std::optional<BasisDepth>(worker_->Wait(r->id)) : worker_->Poll(r->id);
    } catch (...) {
      error = std::current_exception();
    }
    if (!b && !error) break;  // not ready yet
    KeyframeState state;
    {
      // Collected from the worker: out of pending_ whatever happens next.
      std::lock_guard<std::mutex> lock(mutex_);
      pending_.erase(pending_.begin());
      state = r->state;
    }
    if (state == KeyframeState::kRemoved) continue;  // RemoveKeyframe while it waited
    if (!error) {
      r->bases = std::make_unique<BasisDepth>(std::move(*b));
      try {
        Fit(*r, outcome);
      } catch (...) {
        error = std::current_exception();
        // Fit throws only before the keyframe joins the optimizer.
      }
    }
    if (error) {
      outcome.dropped.emplace_back(r->id, WhatOf(error));
      std::lock_guard<std::mutex> lock(mutex_);
      Release(*r, KeyframeState::kFailed);
      ++stats_.failed;
      continue;
    }
    dense += r->state == KeyframeState::kInWindow;
  }
  return dense;
}

int DenseMapper::Process(bool block) {
  CheckMappingCall("Process");
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return 0;
  }
  Outcome outcome;
  const int dense = ProcessLocked(block, outcome);
  outcome.Report();
  return dense;
}

SolveSummary DenseMapper::LocalBundleAdjust() {
  CheckMappingCall("LocalBundleAdjust");
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  CheckNotFinished("LocalBundleAdjust");
  ApplyStagedPoses();
  Timer t;
  const SolveSummary s = optimizer_->LocalBundleAdjust();
  clock_->Add("LBA", t.ElapsedSeconds());
  return s;
}

SolveSummary DenseMapper::GlobalBundleAdjust(bool with_points) {
  CheckMappingCall("GlobalBundleAdjust");
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  CheckNotFinished("GlobalBundleAdjust");
  ApplyStagedPoses();
  Timer t;
  if (with_points) {
    std::vector<MapPoint> points;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      points = OptimizerPoints();
    }
    optimizer_->SetMapPoints(std::move(points));
  }
  const SolveSummary s = optimizer_->GlobalBundleAdjust(with_points);
  clock_->Add("GBA", t.ElapsedSeconds());
  return s;
}

// The host's blocks as the optimizer asks for them: points by its index, not the host's id.
DepthWeightOptimizer::HostBlocks DenseMapper::HostBlocksOf(const PoseBlockOf& pose, const PointBlockOf& point,
                                                           bool marginal_prior) const {
  DepthWeightOptimizer::HostBlocks blocks;
  blocks.pose = pose;
  blocks.T_body_cam = host_camera_.T_body_cam;
  blocks.marginal_prior = marginal_prior;
  if (point) {
    std::vector<int64_t> ids;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const Point& p : points_) ids.push_back(p.id);
    }
    blocks.point = [ids = std::move(ids), point](int index) {
      return index < static_cast<int>(ids.size()) ? point(ids[static_cast<size_t>(index)]) : nullptr;
    };
  }
  return blocks;
}

int DenseMapper::AddFactorsToProblem(ceres::Problem* problem, const PoseBlockOf& pose, const PointBlockOf& point,
                                     bool marginal_prior) {
  CheckMappingCall("AddFactorsToProblem");
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  CheckNotFinished("AddFactorsToProblem");
  ApplyStagedPoses();
  std::vector<MapPoint> points;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    points = OptimizerPoints();
  }
  optimizer_->SetMapPoints(std::move(points));
  return optimizer_->AddFactorsToProblem(problem, HostBlocksOf(pose, point, marginal_prior));
}

void DenseMapper::ReadHostBlocks(const PoseBlockOf& pose, const PointBlockOf& point) {
  CheckMappingCall("ReadHostBlocks");
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  CheckNotFinished("ReadHostBlocks");
  optimizer_->ReadHostBlocks(HostBlocksOf(pose, point, true));
  std::lock_guard<std::mutex> lock(mutex_);
  for (const int64_t id : optimizer_->window_ids()) {
    Record* r = Find(id);
    r->T_cam_world = optimizer_->keyframe(id).T_cam_world;
    r->pose_staged = false;
  }
  if (point) {
    for (Point& p : points_) {
      if (const double* x = point(p.id)) p.position = Eigen::Vector3d(x[0], x[1], x[2]);
    }
  }
}

SolveSummary DenseMapper::Finish(bool global_ba) {
  CheckMappingCall("Finish");
  // An AddKeyframe in flight completes first; later ones are refused.
  std::lock_guard<std::mutex> adding(add_mutex_);
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (finished_) return finish_summary_;
  }
  Outcome outcome;
  ProcessLocked(/*block=*/true, outcome);
  ApplyStagedPoses();
  // "After LBA": every dense keyframe's estimate before GBA (final ones keep their last one).
  const auto take = [&](bool lba) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& r : records_) {
      if (r->state != KeyframeState::kInWindow) continue;
      const Keyframe& k = optimizer_->keyframe(r->id);
      if (lba) r->w_lba = k.weights;
      r->w_final = k.weights;
      r->T_final = k.T_cam_world;
    }
  };
  take(true);
  SolveSummary gba;
  gba.ok = true;
  gba.termination = "nothing to do";
  if (global_ba && stats().dense > 0) {
    gba = GlobalBundleAdjust(/*with_points=*/true);
    if (gba.ok) take(false);
  }
  std::vector<Record*> window;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& r : records_) {
      if (r->state == KeyframeState::kInWindow) window.push_back(r.get());
    }
  }
  for (Record* r : window) Finalize(*r, outcome);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
    finish_summary_ = gba;
  }
  outcome.Report();
  return gba;
}

std::optional<std::pair<cv::Mat, cv::Mat>> DenseMapper::Depth(int64_t id) const {
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  const Record* r;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    r = Find(id);
    if (!r || r->state != KeyframeState::kInWindow) return std::nullopt;
  }
  const Keyframe& k = optimizer_->keyframe(id);
  const cv::Mat confident = r->bases->ConfidenceMask(options_.optimizer.min_confidence);
  return std::make_pair(ConfidentDepth(r->bases->Depth(k.weights), confident), r->bases->confidence);
}

std::vector<int64_t> DenseMapper::WindowIds() const {
  std::lock_guard<std::recursive_mutex> mapping(mapping_mutex_);
  std::lock_guard<std::mutex> lock(mutex_);
  return finished_ ? std::vector<int64_t>() : optimizer_->window_ids();
}

Mesh DenseMapper::ExtractMesh() const {
  std::lock_guard<std::mutex> fusing(fusion_mutex_);
  return fusion_->ExtractMesh();
}

std::vector<std::pair<std::string, double>> DenseMapper::Timings() const { return clock_->Totals(); }

}  // namespace bbc
