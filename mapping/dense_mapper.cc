// DenseMapper (mapping/dense_mapper.h; docs/design.md, "The plug-in"): host keyframes in, the
// network on its worker thread, the single-frame fit (paper Eq. (4)–(6)), the window's LBA
// and marginalization (slam/optimizer.h), the final depths fused into the TSDF.

#include "mapping/dense_mapper.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "common/logging.h"
#include "common/timer.h"
#include "data/frame.h"

namespace bbc {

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

namespace {

// Throws, naming `what` (the keyframe or call) and the map point, unless `depth` is a sensor
// depth a host may hand over: finite and >= 0 (0: none).
void CheckSensorDepth(const std::string& what, int64_t point_id, double depth) {
  if (!(depth >= 0 && std::isfinite(depth))) {
    BBC_THROW() << what << ": map point " << point_id << ": sensor depth " << depth << " (must be >= 0; 0: none)";
  }
}

}  // namespace

struct DenseMapper::Record {
  int64_t id = 0;
  KeyframeState state = KeyframeState::kUnknown;
  // The pose the fit starts from (the host's latest, SetPose).
  Pose T_cam_world;
  cv::Mat image, gray, sparse;
  std::vector<SparseDepthPoint> points;
  std::unique_ptr<BasisDepth> bases;
  Eigen::VectorXd w_fit, w_lba, w_final;
  Pose T_final;
};

DenseMapper::DenseMapper(const DenseMapperOptions& options, const PinholeCamera& camera, cv::Size network_size,
                         InferenceWorker::PredictFunction predict, Callbacks callbacks)
    : options_(options), camera_(camera), callbacks_(std::move(callbacks)), clock_(std::make_unique<StageTimes>()) {
  const std::string invalid = options.Validate();
  if (!invalid.empty()) throw Error("DenseMapperOptions: " + invalid);
  if (!predict) BBC_THROW() << "DenseMapper: no network";
  image_size_ = cv::Size(camera.width(), camera.height());
  if (image_size_.area() <= 0) BBC_THROW() << "DenseMapper: the camera has no size";
  net_size_ = network_size.empty() ? image_size_ : network_size;
  net_camera_ = camera.Resized(net_size_.width, net_size_.height);
  StageTimes* clock = clock_.get();
  worker_ = std::make_unique<InferenceWorker>(
      [clock, predict = std::move(predict)](int64_t id, const cv::Mat& gray, const cv::Mat& sparse) {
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
}

// An image pixel in the network's input (pixel centres map as PinholeCamera::Resized's).
Eigen::Vector2d DenseMapper::ToNetwork(const Eigen::Vector2d& uv) const {
  const double sx = static_cast<double>(net_size_.width) / image_size_.width;
  const double sy = static_cast<double>(net_size_.height) / image_size_.height;
  return Eigen::Vector2d((uv.x() + 0.5) * sx - 0.5, (uv.y() + 0.5) * sy - 0.5);
}

DenseMapper::Record* DenseMapper::Find(int64_t id) const {
  const auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : it->second;
}

KeyframeState DenseMapper::State(int64_t id) const {
  const Record* r = Find(id);
  return r ? r->state : KeyframeState::kUnknown;
}

// Host point `id` at `position`, appended (the optimizer's next index) when new.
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

bool DenseMapper::AddKeyframe(const HostKeyframe& keyframe) {
  const std::string what = "keyframe " + std::to_string(keyframe.id);
  // Everything is checked before anything changes.
  if (!records_.empty() && keyframe.id <= records_.back()->id) {
    BBC_THROW() << what << ": keyframe ids must increase (the previous one was " << records_.back()->id << ")";
  }
  if (keyframe.image.empty() || keyframe.image.depth() != CV_8U ||
      (keyframe.image.channels() != 1 && keyframe.image.channels() != 3)) {
    BBC_THROW() << what << ": the image must be 8-bit grey or BGR";
  }
  if (keyframe.image.size() != image_size_) {
    BBC_THROW() << what << ": the image is " << keyframe.image.cols << "x" << keyframe.image.rows << ", the camera "
                << image_size_.width << "x" << image_size_.height;
  }
  if (!keyframe.T_cam_world.IsFinite()) BBC_THROW() << what << ": the pose is not finite";
  if (keyframe.observations.empty()) BBC_THROW() << what << ": no map points observed (the fit needs their depths)";
  for (const HostObservation& o : keyframe.observations) {
    if (!o.pixel.allFinite() || !o.position.allFinite()) {
      BBC_THROW() << what << ": map point " << o.point_id << " has a non-finite pixel or position";
    }
    CheckSensorDepth(what, o.point_id, o.depth);
  }

  auto r = std::make_unique<Record>();
  r->id = keyframe.id;
  r->T_cam_world = keyframe.T_cam_world;
  const cv::Mat gray = ToGray(keyframe.image);
  cv::Mat bgr = keyframe.image;
  if (bgr.channels() == 1) cv::cvtColor(keyframe.image, bgr, cv::COLOR_GRAY2BGR);
  cv::resize(bgr, r->image, net_size_, 0, 0, cv::INTER_AREA);
  cv::resize(gray, r->gray, net_size_, 0, 0, cv::INTER_AREA);
  // The sparse input: the depths of the map points this keyframe observes.
  r->sparse = cv::Mat::zeros(net_size_, CV_32F);
  for (const HostObservation& o : keyframe.observations) {
    Observe(keyframe.id, o.point_id, o.pixel, o.position, o.depth);
    const double z = (keyframe.T_cam_world * o.position).z();
    const Eigen::Vector2d p = ToNetwork(o.pixel);
    const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
    if (!(z > 0) || x < 0 || y < 0 || x >= net_size_.width || y >= net_size_.height) continue;
    if (r->sparse.at<float>(y, x) > 0) continue;  // first point wins, as in training
    r->sparse.at<float>(y, x) = static_cast<float>(z);
    r->points.push_back({static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
  }
  ++stats_.keyframes;
  Record& record = *r;
  by_id_[r->id] = r.get();
  records_.push_back(std::move(r));
  if (static_cast<int>(record.points.size()) < options_.min_sparse_points) {
    Release(record, KeyframeState::kSkipped);
    ++stats_.skipped;
    return false;
  }
  Timer t;
  if (!worker_->TrySubmit(record.id, record.gray, record.sparse)) {
    ++stats_.blocked;
    worker_->Submit(record.id, record.gray, record.sparse);  // waits for room in the queue
    stats_.blocked_seconds += t.ElapsedSeconds();
  }
  clock_->Add("waiting for the network", t.ElapsedSeconds());
  record.state = KeyframeState::kWaitingForNetwork;
  pending_.push_back(&record);
  return true;
}

void DenseMapper::SetPose(int64_t id, const Pose& T_cam_world) {
  Record* r = Find(id);
  if (!r) BBC_THROW() << "SetPose: no keyframe " << id;
  if (!T_cam_world.IsFinite()) BBC_THROW() << "SetPose: keyframe " << id << ": the pose is not finite";
  if (r->state == KeyframeState::kFinal) BBC_THROW() << "SetPose: keyframe " << id << " is final (fused) already";
  r->T_cam_world = T_cam_world;
  if (r->state == KeyframeState::kInWindow) optimizer_->SetPose(id, T_cam_world);
}

void DenseMapper::SetMapPoints(const std::vector<HostMapPoint>& points) {
  for (const HostMapPoint& p : points) {
    if (!p.position.allFinite()) BBC_THROW() << "SetMapPoints: map point " << p.id << " is not finite";
    if (!p.depths.empty() && p.depths.size() != p.observations.size()) {
      BBC_THROW() << "SetMapPoints: map point " << p.id << ": " << p.depths.size() << " sensor depths for "
                  << p.observations.size() << " observations";
    }
    for (double d : p.depths) CheckSensorDepth("SetMapPoints", p.id, d);
  }
  for (const HostMapPoint& p : points) {
    Point& q = PointAt(p.id, p.position);
    if (p.observations.empty()) continue;
    q.observations = p.observations;
    q.depths = p.depths.empty() ? std::vector<double>(p.observations.size(), 0.0) : p.depths;
  }
}

// The host's points as the optimizer knows them: by first-seen index, observations in network pixels.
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

// A keyframe whose bases arrived: the single-frame fit, into the window, LBA.
void DenseMapper::Fit(Record& r) {
  const BasisDepth& b = *r.bases;
  if (!(b.size() == net_size_)) {
    BBC_THROW() << "keyframe " << r.id << ": the network returned " << b.size().width << "x" << b.size().height
                << " bases for a " << net_size_.width << "x" << net_size_.height << " input (a model of another stride?)";
  }
  if (num_bases_ == 0) num_bases_ = b.num_bases();
  if (b.num_bases() != num_bases_) {
    BBC_THROW() << "keyframe " << r.id << ": the network returned " << b.num_bases() << " bases, earlier ones " << num_bases_;
  }
  if (callbacks_.before_fit) callbacks_.before_fit(r.id);
  const auto skip = [&] {
    Release(r, KeyframeState::kSkipped);
    ++stats_.skipped;
  };
  WeightFitOptions fit(options_.fit);
  fit.min_confidence = options_.optimizer.min_confidence;
  WeightFit w;
  try {
    w = FitWeights(b, r.points, fit);
  } catch (const Error& e) {
    LogWarning("keyframe " + std::to_string(r.id) + ": no dense depth (" + e.what() + ")");
    skip();
    return;
  }
  if (w.used < std::max(options_.min_sparse_points, num_bases_)) {
    skip();
    return;
  }
  r.w_fit = w.weights;
  Keyframe k;
  k.id = r.id;
  k.T_cam_world = r.T_cam_world;
  k.basis_depth = r.bases.get();
  k.camera = net_camera_;
  k.weights = w.weights;
  PixelSelectionOptions pixels = options_.pixels;
  pixels.seed = static_cast<uint64_t>(r.id);
  for (const Eigen::Vector2i& p : SelectPixels(r.gray, pixels, b.confidence)) k.samples.emplace_back(p.cast<double>());
  Timer t;
  optimizer_->SetMapPoints(OptimizerPoints());
  optimizer_->AddKeyframe(k);
  clock_->Add("marginalization", t.ElapsedSeconds());
  r.state = KeyframeState::kInWindow;
  ++stats_.dense;
  stats_.marginalized = optimizer_->num_marginalized();
  if (options_.local_ba) {
    t.Restart();
    const SolveSummary s = optimizer_->LocalBundleAdjust();
    clock_->Add("LBA", t.ElapsedSeconds());
    if (!s.ok && s.termination != "nothing to do") LogWarning("keyframe " + std::to_string(r.id) + ": LBA " + s.message);
  }
  FinalizeLeft();
}

// With marginalization, a keyframe that left the window is never solved again.
void DenseMapper::FinalizeLeft() {
  if (!options_.optimizer.marginalize) return;
  const std::vector<int64_t> window = optimizer_->window_ids();
  for (auto& r : records_) {
    if (r->state != KeyframeState::kInWindow || std::count(window.begin(), window.end(), r->id)) continue;
    const Keyframe& k = optimizer_->keyframe(r->id);
    r->w_lba = k.weights;
    r->w_final = k.weights;
    r->T_final = k.T_cam_world;
    Finalize(*r);
  }
}

// A keyframe done with (skipped or final): only its id, state and poses stay.
void DenseMapper::Release(Record& r, KeyframeState state) {
  r.state = state;
  r.bases.reset();
  r.image.release();
  r.gray.release();
  r.sparse.release();
  r.points.clear();
}

// The final depth: masked, fused at the final pose, handed to on_final; bases and images freed.
void DenseMapper::Finalize(Record& r) {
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
  f.confident = b.ConfidenceMask(options_.optimizer.min_confidence);
  const cv::Mat depth = cv::max(b.Depth(r.w_final), 0);
  f.depth = ConfidentDepth(depth, f.confident);
  Timer t;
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
    fusion_->Integrate(r.image, depth, net_camera_, r.T_final, weight);
  } else {
    f.fused = f.depth > 0;
    fusion_->Integrate(r.image, f.depth, net_camera_, r.T_final);
  }
  clock_->Add("fusion", t.ElapsedSeconds());
  if (callbacks_.on_final) callbacks_.on_final(f);
  Release(r, KeyframeState::kFinal);
  ++stats_.finalized;
}

int DenseMapper::Process(bool block) {
  int dense = 0;
  while (!pending_.empty()) {
    Record& r = *pending_.front();
    std::optional<BasisDepth> b;
    if (block) {
      b = worker_->Wait(r.id);
    } else {
      b = worker_->Poll(r.id);
      if (!b) break;
    }
    r.bases = std::make_unique<BasisDepth>(std::move(*b));
    pending_.erase(pending_.begin());
    Fit(r);
    dense += r.state == KeyframeState::kInWindow;
  }
  return dense;
}

SolveSummary DenseMapper::LocalBundleAdjust() {
  Timer t;
  const SolveSummary s = optimizer_->LocalBundleAdjust();
  clock_->Add("LBA", t.ElapsedSeconds());
  return s;
}

SolveSummary DenseMapper::GlobalBundleAdjust(bool with_points) {
  Timer t;
  if (with_points) optimizer_->SetMapPoints(OptimizerPoints());
  const SolveSummary s = optimizer_->GlobalBundleAdjust(with_points);
  clock_->Add("GBA", t.ElapsedSeconds());
  return s;
}

// The host's blocks as the optimizer asks for them: points by its index, not the host's id.
DepthWeightOptimizer::HostBlocks DenseMapper::HostBlocksOf(const PoseBlockOf& pose, const PointBlockOf& point) const {
  DepthWeightOptimizer::HostBlocks blocks;
  blocks.pose = pose;
  if (point) {
    blocks.point = [this, point](int index) { return point(points_.at(static_cast<size_t>(index)).id); };
  }
  return blocks;
}

int DenseMapper::AddFactorsToProblem(ceres::Problem* problem, const PoseBlockOf& pose, const PointBlockOf& point) {
  optimizer_->SetMapPoints(OptimizerPoints());
  return optimizer_->AddFactorsToProblem(problem, HostBlocksOf(pose, point));
}

void DenseMapper::ReadHostBlocks(const PoseBlockOf& pose, const PointBlockOf& point) {
  optimizer_->ReadHostBlocks(HostBlocksOf(pose, point));
  for (const int64_t id : optimizer_->window_ids()) Find(id)->T_cam_world = optimizer_->keyframe(id).T_cam_world;
  if (point) {
    for (Point& p : points_) {
      if (const double* x = point(p.id)) p.position = Eigen::Vector3d(x[0], x[1], x[2]);
    }
  }
}

SolveSummary DenseMapper::Finish(bool global_ba) {
  Process(/*block=*/true);
  // "After LBA": every dense keyframe's estimate before GBA (final ones keep their last one).
  const auto take = [&](bool lba) {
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
  if (global_ba && stats_.dense > 0) {
    gba = GlobalBundleAdjust(/*with_points=*/true);
    if (gba.ok) take(false);
  }
  for (auto& r : records_) {
    if (r->state == KeyframeState::kInWindow) Finalize(*r);
  }
  return gba;
}

std::optional<std::pair<cv::Mat, cv::Mat>> DenseMapper::Depth(int64_t id) const {
  const Record* r = Find(id);
  if (!r || r->state != KeyframeState::kInWindow) return std::nullopt;
  const Keyframe& k = optimizer_->keyframe(id);
  const cv::Mat confident = r->bases->ConfidenceMask(options_.optimizer.min_confidence);
  return std::make_pair(ConfidentDepth(r->bases->Depth(k.weights), confident), r->bases->confidence);
}

Mesh DenseMapper::ExtractMesh() const { return fusion_->ExtractMesh(); }

std::vector<std::pair<std::string, double>> DenseMapper::Timings() const { return clock_->Totals(); }

}  // namespace bbc
