#include "slam_app/pipeline.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "common/check.h"
#include "common/depth_fill.h"
#include "common/depth_metrics.h"
#include "common/file_util.h"
#include "common/logging.h"
#include "common/process.h"
#include "common/progress.h"
#include "common/table.h"
#include "common/timer.h"
#include "common/trajectory_metrics.h"
#include "data/dataset.h"
#include "imageio/image_io.h"
#include "mesh/mesh.h"
#include "runtime/basis_room.h"
#include "slam_app/report.h"
#include "slam_app/span_room.h"

namespace bbc {

void SlamOptions::Visit(OptionsVisitor& v) {
  v.Section("frontend", frontend);
  DenseMapperOptions::Visit(v);
  v.Field("global_ba", global_ba);
  v.Field("mono_point_prior_sigma", mono_point_prior_sigma);
  v.Field("max_frames", max_frames);
  v.Field("report_keyframes", report_keyframes);
  v.Field("mesh_threshold", mesh_threshold);
  v.Field("mesh_samples", mesh_samples);
}

std::string SlamOptions::Validate() const {
  return Validator("")
      .Section("frontend", frontend.Validate())
      .Merge(DenseMapperOptions::Validate())
      .InRange("mono_point_prior_sigma", mono_point_prior_sigma, 0.0, 1e3)
      .Require(max_frames == 0 || max_frames >= 2, "max_frames", max_frames, "must be 0 (every frame) or >= 2")
      .InRange("report_keyframes", report_keyframes, 0, 1000)
      .Require(mesh_threshold > 0 && mesh_threshold < 10, "mesh_threshold", mesh_threshold, "must be in (0, 10)")
      .InRange("mesh_samples", mesh_samples, 1000, 10000000)
      .message();
}

const char* StageName(Stage stage) {
  switch (stage) {
    case Stage::kSparse: return "Sp";
    case Stage::kNearestFill: return "nearest fill";
    case Stage::kLinearFill: return "linear fill";
    case Stage::kNetworkFit: return "network fit";
    case Stage::kAfterLba: return "after LBA";
    case Stage::kAfterGba: return "after GBA";
    case Stage::kBestFit: return "best fit of the bases";
  }
  return "?";
}

namespace {

// The median of ground truth / depth over the pixels where both are positive (1 when none):
// the per-image median scaling of monocular depth evaluation.
double MedianScale(const cv::Mat& depth, const cv::Mat& ground_truth) {
  std::vector<double> ratios;
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) {
      const float d = depth.at<float>(y, x), g = ground_truth.at<float>(y, x);
      if (g > kMinValidDepth && d > 0) ratios.push_back(g / d);
    }
  }
  if (ratios.empty()) return 1.0;
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  return ratios[ratios.size() / 2];
}

// |pred − gt| over the valid ground truth (and `mask`, when given), every second pixel and row.
void CollectErrors(const cv::Mat& pred, const cv::Mat& gt, const cv::Mat& mask, std::vector<float>* out) {
  for (int y = 0; y < gt.rows; y += 2) {
    for (int x = 0; x < gt.cols; x += 2) {
      const float g = gt.at<float>(y, x), p = pred.at<float>(y, x);
      if (!(g > kMinValidDepth) || (!mask.empty() && mask.at<uint8_t>(y, x) == 0)) continue;
      out->push_back(std::abs(p - g));
    }
  }
}

std::string Fixed(double value, int digits) {
  if (!std::isfinite(value)) return "–";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << value;
  return s.str();
}

// The estimate → ground truth transform from whole poses: Umeyama on the camera centres and
// on points 0.5 m along each camera axis. Centres alone (evo's APE alignment) leave the
// rotation about a short, nearly straight path free, which moves a mesh by metres.
// With scale, the estimate's axis points are 0.5 m / s from its centres, s the scale of the
// centres' alignment (the same points in both worlds).
Similarity PoseAlignment(const std::vector<Pose>& estimate, const std::vector<Pose>& ground_truth, bool with_scale) {
  double estimate_length = 0.5;
  if (with_scale) {
    std::vector<Eigen::Vector3d> src, dst;
    for (size_t i = 0; i < estimate.size(); ++i) {
      src.push_back(estimate[i].Inverse().translation());
      dst.push_back(ground_truth[i].Inverse().translation());
    }
    const double s = Umeyama(src, dst, true).scale;
    if (s > 0 && std::isfinite(s)) estimate_length = 0.5 / s;
  }
  std::vector<Eigen::Vector3d> src, dst;
  for (size_t i = 0; i < estimate.size(); ++i) {
    const Pose e = estimate[i].Inverse(), g = ground_truth[i].Inverse();
    for (int axis = -1; axis < 3; ++axis) {
      const Eigen::Vector3d unit = axis < 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(Eigen::Vector3d::Unit(axis));
      src.push_back(e * (estimate_length * unit));
      dst.push_back(g * (0.5 * unit));
    }
  }
  return Umeyama(src, dst, with_scale);
}

// One run of `bbc slam`: our front end playing the sequence as a host SLAM does, driving the
// plug-in (DenseMapper) per keyframe; each method has one job.
class SlamSession {
 public:
  SlamSession(const SlamRun& run, const SlamOptions& options);
  SlamSummary Run();

 private:
  // Per keyframe, what the evaluation needs beside the mapper's output.
  struct KeyframeTruth {
    double timestamp = 0;
    std::optional<Pose> T_gt;
    cv::Mat ground_truth;  // at the network's size; empty without depth
    // rgbd: the sensor depth at each map point's view in this keyframe (by the point's index;
    // the views of a keyframe are all made with it), while the keyframe may still be solved
    // (GBA's sensor depth factors).
    std::unordered_map<int64_t, double> view_depths;
  };
  // Keyframe input: one frame through the front end, a new keyframe to the mapper.
  void TrackFrame(size_t index, Frame frame);
  void AddKeyframe(size_t index, const Frame& frame, const FrameResult& result);
  // The front end's map points and keyframe pose as the host's latest estimate.
  std::vector<HostMapPoint> HostPoints() const;
  // Hands the mapper the front end's latest map points (with the sensor depth of their views
  // in rgbd) and the pose of every keyframe that is not final yet (its local BA moves them in
  // mono after they were added).
  void HandOverHostEstimate();
  // The sensor depth of map point `point`'s view in `keyframe` in rgbd; 0 when none.
  double ViewDepth(int64_t keyframe, int64_t point) const;
  // Stage metrics and per-keyframe outputs of a final keyframe.
  void OnFinal(const FinalKeyframe& kf);
  // After the sequence: the outputs (metrics, trajectory, mesh, report).
  SlamSummary WriteOutputs(const SolveSummary& gba, bool run_gba, const Timer& total);
  // The depth metrics per stage as Markdown; `rows` gets its cells (the report's main table).
  std::string DepthTable(Json* metrics, std::vector<std::vector<std::string>>* rows) const;
  // The bases' room (metrics.json "room") as a paragraph of metrics.md.
  std::string RoomText(Json* metrics) const;
  std::string TrajectoryAndMeshTables(Json* metrics, ReportData* report, Mesh mesh);

  const SlamRun& run_;
  const SlamOptions& options_;
  const Dataset& sequence_;
  size_t frames_ = 0;
  // The front end's mode, resolved once (options_.frontend.mode is its name).
  FrontendMode mode_ = FrontendMode::kRgbd;
  bool mono_ = false;
  PinholeCamera camera_;
  Frame first_;
  StagingDir staging_;
  std::string dir_;
  Odometry odometry_;
  std::unique_ptr<DenseMapper> mapper_;
  // Seconds of our own stages (the mapper times its own).
  StageTimes clock_;

  std::map<int64_t, KeyframeTruth> truth_;
  std::vector<StampedPose> trajectory_;
  std::vector<Pose> estimate_with_gt_, gt_poses_;
  int keyframes_ = 0, skipped_without_points_ = 0, lost_frames_ = 0, skipped_frames_ = 0;
  // Before tracking starts, what says why it does not: the most tracks of a frame, any usable depth.
  int max_tracks_ = 0;
  bool any_depth_ = false;
  std::vector<std::pair<int64_t, double>> rss_;
  // Final keyframes in order: id and final pose.
  std::vector<std::pair<int64_t, Pose>> finals_;
  std::map<Stage, std::vector<DepthMetrics>> all_, confident_;
  std::map<Stage, std::vector<float>> errors_;
  std::vector<double> confident_shares_, point_shares_, fused_shares_;
  // The bases' room and what the views share of it (slam_app/span_room.h); made at the first
  // keyframe with ground truth.
  std::optional<SpanRoom> room_;
  // The map's depth scale per keyframe: the median of ground truth / map-point depth (1 in
  // rgbd; in mono the monocular map's scale, whose spread over the keyframes is its
  // inconsistency).
  std::vector<double> map_scales_;
  std::vector<ReportKeyframe> strip_;
  int64_t strip_step_ = 0, next_strip_frame_ = 0;
  std::string keyframe_lines_;
};

// The sequence's first frame fixes the camera and the network's size.
SlamSession::SlamSession(const SlamRun& run, const SlamOptions& options)
    : run_(run),
      options_(options),
      sequence_(*run.sequence),
      frames_(std::min(run.sequence->size(), options.max_frames > 0 ? static_cast<size_t>(options.max_frames) : run.sequence->size())),
      mode_(options.frontend.Mode()),
      mono_(mode_ == FrontendMode::kMono),
      first_(frames_ >= 2 ? run.sequence->Get(0) : Frame()),
      staging_(run.out, run.overwrite),
      dir_(staging_.path()),
      odometry_(options.frontend, first_.camera) {
  camera_ = first_.camera;
  for (const char* sub : {"depth/sparse", "depth/fit", "depth/lba", "depth/gba", "confidence"}) {
    CreateDirectories(dir_ + "/" + sub);
  }
  DenseMapper::Callbacks callbacks;
  // Before a keyframe is fitted: the front end's latest points and pose (its local BA refines
  // them in mono), as a host hands over its estimate.
  callbacks.before_fit = [this](int64_t) { HandOverHostEstimate(); };
  callbacks.on_final = [this](const FinalKeyframe& kf) { OnFinal(kf); };
  DenseMapperOptions mapper_options = options;
  if (mono_) mapper_options.optimizer.point_prior_sigma = options.mono_point_prior_sigma;
  // `bbc slam` never corrects a final keyframe's pose: it keeps no copy of what it fused.
  mapper_options.refusable = false;
  mapper_ = std::make_unique<DenseMapper>(mapper_options, camera_, *run.model, std::move(callbacks));
  strip_step_ = options.report_keyframes > 0 ? std::max<int64_t>(1, frames_ / options.report_keyframes) : 0;
}

void SlamSession::HandOverHostEstimate() {
  for (auto& [id, truth] : truth_) {
    const KeyframeState state = mapper_->State(id);
    if (state == KeyframeState::kWaitingForNetwork || state == KeyframeState::kInWindow) {
      mapper_->SetPose(id, odometry_.KeyframePose(id));
    } else {
      truth.view_depths.clear();  // never solved again (final or skipped)
    }
  }
  mapper_->SetMapPoints(HostPoints());
}

double SlamSession::ViewDepth(int64_t keyframe, int64_t point) const {
  const auto it = truth_.find(keyframe);
  if (it == truth_.end()) return 0;
  const auto depth = it->second.view_depths.find(point);
  return depth == it->second.view_depths.end() ? 0 : depth->second;
}

std::vector<HostMapPoint> SlamSession::HostPoints() const {
  std::vector<HostMapPoint> out;
  out.reserve(odometry_.points().size());
  for (size_t k = 0; k < odometry_.points().size(); ++k) {
    const FrontendPoint& p = odometry_.points()[k];
    HostMapPoint h{static_cast<int64_t>(k), p.position, p.observations, {}};
    if (mode_ == FrontendMode::kRgbd) {
      for (const auto& [id, uv] : p.observations) h.depths.push_back(ViewDepth(id, static_cast<int64_t>(k)));
    }
    out.push_back(std::move(h));
  }
  return out;
}

void SlamSession::AddKeyframe(size_t index, const Frame& frame, const FrameResult& result) {
  ++keyframes_;
  const cv::Size net_size = mapper_->network_size();
  KeyframeTruth& truth = truth_[static_cast<int64_t>(index)];
  truth.timestamp = frame.timestamp;
  truth.T_gt = frame.T_cam_world;
  if (!frame.depth.empty()) cv::resize(frame.depth, truth.ground_truth, net_size, 0, 0, cv::INTER_NEAREST);
  HostKeyframe kf;
  kf.id = static_cast<int64_t>(index);
  kf.image = frame.image;
  kf.pose = result.T_cam_world;
  // The map points this keyframe observes, in the front end's order.
  for (size_t k = 0; k < odometry_.points().size(); ++k) {
    const FrontendPoint& p = odometry_.points()[k];
    for (const auto& [id, uv] : p.observations) {
      if (id != kf.id) continue;
      const double depth = mode_ == FrontendMode::kRgbd ? UsableSensorDepth(frame.depth, uv, options_.frontend, /*bilinear=*/true) : 0;
      if (depth > 0) truth.view_depths[static_cast<int64_t>(k)] = depth;
      kf.observations.push_back({static_cast<int64_t>(k), uv, p.position, depth});
    }
  }
  if (kf.observations.empty()) {
    ++skipped_without_points_;
    return;
  }
  mapper_->SetMapPoints(HostPoints());  // the optimizer knows points in the front end's order
  mapper_->AddKeyframe(kf);             // waits only when the inference queue is full
}

void SlamSession::TrackFrame(size_t i, Frame frame) {
  const std::string source = "frame " + std::to_string(i) + " (" + frame.id + ")";
  if (!(frame.camera == camera_)) BBC_THROW() << source << ": the camera changed within the sequence";
  if (mode_ == FrontendMode::kGtPose && !frame.T_cam_world) {
    BBC_THROW() << source << ": no ground-truth pose (gt-pose mode needs one for every frame)";
  }
  if (mode_ == FrontendMode::kRgbd && frame.depth.empty()) {
    BBC_THROW() << source << ": no depth image (rgbd mode needs one for every frame)";
  }
  const cv::Mat gray = ToGray(frame.image);
  Timer t;
  const FrameResult r = odometry_.Process(gray, frame.depth, frame.T_cam_world, frame.timestamp);
  clock_.Add("tracking", t.ElapsedSeconds());
  max_tracks_ = std::max(max_tracks_, r.tracks);
  if (!any_depth_ && !frame.depth.empty()) {
    any_depth_ = cv::countNonZero((frame.depth >= options_.frontend.min_depth) & (frame.depth <= options_.frontend.max_depth)) > 0;
  }
  if (!r.initialized) {
    ++skipped_frames_;
    return;
  }
  lost_frames_ += r.lost;
  trajectory_.push_back({frame.timestamp, r.T_cam_world});
  if (frame.T_cam_world) {
    estimate_with_gt_.push_back(r.T_cam_world);
    gt_poses_.push_back(*frame.T_cam_world);
  }
  if (r.keyframe) AddKeyframe(i, frame, r);
  mapper_->Process(/*block=*/false);
}

// Depth per stage, masked outputs, metrics against the ground truth: once a keyframe's
// estimate is final, after which the mapper frees its bases and images.
void SlamSession::OnFinal(const FinalKeyframe& kf) {
  const BasisDepth& b = *kf.bases;
  const cv::Mat& mask = kf.confident;
  std::map<Stage, cv::Mat> depth;
  depth[Stage::kNearestFill] = FillSparseDepth(kf.sparse, FillKind::kNearest);
  depth[Stage::kLinearFill] = FillSparseDepth(kf.sparse, FillKind::kLinear);
  depth[Stage::kNetworkFit] = b.Depth(kf.w_fit);
  depth[Stage::kAfterLba] = b.Depth(kf.w_lba);
  depth[Stage::kAfterGba] = b.Depth(kf.w_final);
  char name[32];
  std::snprintf(name, sizeof(name), "%06lld.png", static_cast<long long>(kf.id));
  WriteDepthPng(dir_ + "/depth/sparse/" + name, kf.sparse, 1000.0);
  WriteDepthPng(dir_ + "/depth/fit/" + name, ConfidentDepth(depth[Stage::kNetworkFit], mask), 1000.0);
  WriteDepthPng(dir_ + "/depth/lba/" + name, ConfidentDepth(depth[Stage::kAfterLba], mask), 1000.0);
  WriteDepthPng(dir_ + "/depth/gba/" + name, kf.depth, 1000.0);
  if (b.has_confidence()) WriteImage(dir_ + "/confidence/" + name, ColorizeConfidence(b.confidence));
  const KeyframeTruth& truth = truth_.at(kf.id);
  keyframe_lines_ += ToTumLine({truth.timestamp, kf.T_final}) + "\n";
  finals_.emplace_back(kf.id, kf.T_final);
  if (!truth.ground_truth.empty()) {
    const cv::Mat& gt = truth.ground_truth;
    // mono: each stage's depth scaled by its median ratio to the ground truth before it is
    // compared (median scaling; the map's scale is free).
    const double map_scale = MedianScale(kf.sparse, gt);
    if (cv::countNonZero(kf.sparse > 0) > 0) map_scales_.push_back(map_scale);
    const cv::Mat sparse = mono_ ? kf.sparse * map_scale : kf.sparse;
    if (mono_) {
      for (auto& [stage, d] : depth) d = d * MedianScale(d, gt);
    }
    const cv::Mat has_gt = gt > kMinValidDepth;
    const int valid = cv::countNonZero(has_gt);
    // Not median-scaled in mono: a scaled depth is still a choice of weights, so the
    // least-squares fit to the metric ground truth bounds the scaled stages too.
    depth[Stage::kBestFit] = b.Depth(BestFitWeights(b, gt, has_gt));
    if (!room_) room_.emplace(mapper_->network_camera());
    room_->Add(depth[Stage::kNetworkFit], depth[Stage::kBestFit], gt, truth.T_gt);
    if (valid > 0) {
      confident_shares_.push_back(cv::countNonZero(has_gt & mask) / double(valid));
      // How much of each view each stage covers: the map points, the confident
      // pixels (above) and the pixels fused into the TSDF.
      point_shares_.push_back(cv::countNonZero(has_gt & (kf.sparse > 0)) / double(valid));
      fused_shares_.push_back(kf.fused.empty() ? 0.0 : cv::countNonZero(has_gt & kf.fused) / double(valid));
    }
    all_[Stage::kSparse].push_back(ComputeDepthMetrics(sparse, gt, sparse > 0));
    confident_[Stage::kSparse].push_back(all_[Stage::kSparse].back());
    CollectErrors(sparse, gt, sparse > 0, &errors_[Stage::kSparse]);
    for (const auto& [stage, d] : depth) {
      all_[stage].push_back(ComputeDepthMetrics(d, gt));
      confident_[stage].push_back(ComputeDepthMetrics(d, gt, mask));
      if (stage != Stage::kNearestFill) CollectErrors(d, gt, cv::Mat(), &errors_[stage]);
    }
  }
  if (strip_step_ > 0 && kf.id >= next_strip_frame_ && static_cast<int>(strip_.size()) < options_.report_keyframes) {
    strip_.push_back({kf.id, kf.image, kf.points, b.confidence, depth[Stage::kNetworkFit], depth[Stage::kAfterGba],
                      truth.ground_truth, mask});
    next_strip_frame_ = kf.id + strip_step_;
  }
}

SlamSummary SlamSession::Run() {
  Timer total;
  {
    ProgressBar progress("slam " + options_.frontend.mode, static_cast<int64_t>(frames_), "frames");
    for (size_t i = 0; i < frames_; ++i) {
      TrackFrame(i, i == 0 ? std::move(first_) : sequence_.Get(i));
      // Resident memory at every tenth of the sequence (flat when keyframes are freed).
      if ((i + 1) % std::max<size_t>(1, frames_ / 10) == 0) rss_.push_back({static_cast<int64_t>(i + 1), CurrentRssMiB()});
      progress.Advance();
    }
  }
  mapper_->Process(/*block=*/true);
  if (trajectory_.empty()) {
    // Say which cause it was: no depth at all, too few corners, or (mono) too little motion.
    const std::string frames = "frames 0-" + std::to_string(frames_ - 1) + ": tracking never started";
    if (mode_ == FrontendMode::kRgbd && !any_depth_) {
      BBC_THROW() << frames << ": no depth image holds a usable depth (all zero, or outside slam.frontend.min_depth = "
                  << options_.frontend.min_depth << " … max_depth = " << options_.frontend.max_depth << " m)";
    }
    if (max_tracks_ >= options_.frontend.min_inliers && mono_) {
      BBC_THROW() << frames << ": the mono initialization found no pair of frames with slam.frontend.mono_init_parallax_deg = "
                  << options_.frontend.mono_init_parallax_deg << "° of median parallax within slam.frontend.max_init_frames = "
                  << options_.frontend.max_init_frames << " (up to " << max_tracks_
                  << " tracks: the camera must move sideways at the start, not only rotate)";
    }
    BBC_THROW() << frames << " (at most " << max_tracks_ << " usable corners in a frame, slam.frontend.min_inliers = "
                << options_.frontend.min_inliers << " needed): is the sequence textureless, or do slam.frontend.tracker's "
                << "settings (max_features " << options_.frontend.tracker.max_features << ", fast_threshold "
                << options_.frontend.tracker.fast_threshold << ") let too few corners through?";
  }
  if (mapper_->stats().dense == 0) {
    const DenseMapper::Stats s = mapper_->stats();
    BBC_THROW() << "sequence: no keyframe got a dense depth (" << keyframes_ << " keyframes: "
                << skipped_without_points_ + s.skipped - s.unconfident << " with fewer than slam.min_sparse_points = "
                << options_.min_sparse_points << " map-point depths, " << s.unconfident
                << " whose map points the network is not confident at, below slam.optimizer.min_confidence = "
                << options_.optimizer.min_confidence << ")";
  }
  // gt-pose: the poses are the ground truth, and GBA would only move them (it solves poses).
  const bool run_gba = options_.global_ba && mode_ != FrontendMode::kGtPose;
  HandOverHostEstimate();
  const SolveSummary gba = mapper_->Finish(run_gba);
  if (run_gba && !gba.ok) LogWarning("GBA: " + gba.message + " (keeping the LBA estimate)");
  return WriteOutputs(gba, run_gba, total);
}

std::string SlamSession::DepthTable(Json* metrics, std::vector<std::vector<std::string>>* rows_out) const {
  const double min_conf = options_.optimizer.min_confidence;
  std::vector<std::vector<std::string>>& rows = *rows_out;
  rows = {{"stage", "RMSE (m)", "MAE (m)", "δ1", "RMSE confident (m)", "δ1 confident", "× linear fill"}};
  if (all_.empty()) return Table::FromRows({rows[0], {"(no ground-truth depth in this sequence)", "", "", "", "", "", ""}}).Markdown();
  double confident_share = 0;
  for (double c : confident_shares_) confident_share += c / confident_shares_.size();
  const double linear = AverageMetrics(all_.at(Stage::kLinearFill)).rmse;
  for (const Stage stage : kStages) {
    const DepthMetrics a = AverageMetrics(all_.at(stage)), c = AverageMetrics(confident_.at(stage));
    const bool sparse = stage == Stage::kSparse;
    // The best fit minimizes the RMSE over all pixels only: it bounds no other column.
    const bool bound = stage == Stage::kBestFit;
    Json j;
    j["all"] = MetricsToJson(a);
    if (!bound) j["confident"] = MetricsToJson(c);
    (*metrics)["depth"][StageName(stage)] = j;
    rows.push_back({StageName(stage), Fixed(a.rmse, 4), bound ? "–" : Fixed(a.mae, 4), bound ? "–" : Fixed(a.delta1, 3),
                    sparse || bound ? "–" : Fixed(c.rmse, 4), sparse || bound ? "–" : Fixed(c.delta1, 3),
                    sparse ? "–" : Fixed(a.rmse / linear, 3)});
  }
  std::string table = Table::FromRows(rows).Markdown() + "\nConfident pixels: " + Fixed(100 * confident_share, 1) +
                      " % of the pixels with ground truth (C ≥ " + Fixed(min_conf, 2) + ").\n";
  if (room_) table += RoomText(metrics);
  if (mono_) {
    table += "Monocular: each stage's depth of a keyframe is scaled by its median ratio to the ground truth before it is "
             "compared (median scaling; the map's scale is free).\n";
  }
  (*metrics)["depth_scaling"] = mono_ ? "median ratio to the ground truth per keyframe and stage" : "none";
  return table;
}

// What the span leaves and what the optimizer takes of it (docs/design.md, "The bases'
// room"): the room is fit − best fit (mean per-keyframe RMSE), the share taken is
// (fit − after GBA) / room; the fit's pooled error split into its in-span and out-of-span
// parts, and the share of the in-span error that co-visible keyframes share (which making
// the views agree cannot remove).
std::string SlamSession::RoomText(Json* metrics) const {
  const SpanRoomSummary r = room_->Summary();
  const double fit = AverageMetrics(all_.at(Stage::kNetworkFit)).rmse;
  const double best = AverageMetrics(all_.at(Stage::kBestFit)).rmse;
  const double lba = AverageMetrics(all_.at(Stage::kAfterLba)).rmse;
  const double gba = AverageMetrics(all_.at(Stage::kAfterGba)).rmse;
  const double room = fit - best;
  const double taken_lba = room > 0 ? (fit - lba) / room : NAN, taken = room > 0 ? (fit - gba) / room : NAN;
  const auto finite = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  (*metrics)["room"] = {{"best_fit_over_fit", finite(best / fit)},
                        {"after_gba_over_fit", finite(gba / fit)},
                        {"room_taken_lba", finite(taken_lba)},
                        {"room_taken", finite(taken)},
                        {"fit_rms", r.fit_rms},
                        {"in_span_rms", r.in_span_rms},
                        {"out_of_span_rms", r.out_of_span_rms},
                        {"pairs", r.pairs},
                        {"covisible_points", r.covisible_points},
                        {"covisible_share", finite(r.covisible_share)},
                        {"shared_share", finite(r.shared_share)}};
  return "The bases' room: best fit / fit " + Fixed(best / fit, 3) + ", after GBA / fit " + Fixed(gba / fit, 3) +
         "; share of the room taken " + Fixed(taken_lba, 2) + " after LBA, " + Fixed(taken, 2) +
         " after GBA. The fit's error (pooled RMS " + Fixed(r.fit_rms, 4) + " m) is " + Fixed(r.in_span_rms, 4) +
         " m in the bases' span and " + Fixed(r.out_of_span_rms, 4) + " m outside it; of the in-span error at the " +
         std::to_string(r.covisible_points) + " points two neighbouring keyframes both see (" + std::to_string(r.pairs) +
         " pairs, ground-truth poses), " + Fixed(100 * r.shared_share, 1) +
         " % is shared by both views (which making them agree cannot remove).\n";
}

// APE (SE(3) alignment; Sim(3) in mono, where the scale is free) and the mesh metrics
// (NICE-SLAM's protocol) in the ground truth's world, over what the keyframes saw.
std::string SlamSession::TrajectoryAndMeshTables(Json* metrics, ReportData* report, Mesh mesh) {
  const bool with_scale = mono_;
  std::string table;
  std::vector<std::vector<std::string>> trajectory_rows = {{"trajectory", "poses", "APE RMSE (m)", "APE max (m)", "path (m)"}};
  Similarity alignment;
  bool aligned = false;
  if (gt_poses_.size() >= 3) {
    const ApeResult frames_ape = ComputeApe(estimate_with_gt_, gt_poses_, with_scale);
    (*metrics)["ape"]["frames"] = {{"rmse", frames_ape.rmse}, {"mean", frames_ape.mean}, {"max", frames_ape.max},
                                   {"poses", frames_ape.poses}, {"path_length", frames_ape.path_length},
                                   {"alignment", with_scale ? "Sim(3)" : "SE(3)"}, {"scale", frames_ape.alignment.scale}};
    trajectory_rows.push_back({"every frame (front end)", std::to_string(frames_ape.poses), Fixed(frames_ape.rmse, 4),
                               Fixed(frames_ape.max, 4), Fixed(frames_ape.path_length, 3)});
    // The same keyframes as the front end left them (after its local BA in mono), and final:
    // what the dense back end's optimization did to the trajectory.
    std::vector<Pose> kf_est, kf_front, kf_gt;
    for (const auto& [id, T_final] : finals_) {
      const KeyframeTruth& truth = truth_.at(id);
      if (!truth.T_gt) continue;
      kf_est.push_back(T_final);
      kf_front.push_back(odometry_.KeyframePose(id));
      kf_gt.push_back(*truth.T_gt);
    }
    if (kf_est.size() >= 3) {
      const ApeResult front_ape = ComputeApe(kf_front, kf_gt, with_scale);
      const ApeResult kf_ape = ComputeApe(kf_est, kf_gt, with_scale);
      (*metrics)["ape"]["keyframes_front_end"] = {{"rmse", front_ape.rmse}, {"max", front_ape.max}, {"poses", front_ape.poses}};
      (*metrics)["ape"]["keyframes_final"] = {{"rmse", kf_ape.rmse}, {"max", kf_ape.max}, {"poses", kf_ape.poses}};
      // Not in gt-pose, whose front-end poses are the ground truth (a ratio of round-off).
      if (front_ape.rmse > 1e-6) (*metrics)["ape"]["final_vs_front_end"] = kf_ape.rmse / front_ape.rmse;
      trajectory_rows.push_back({"keyframes, front end", std::to_string(front_ape.poses), Fixed(front_ape.rmse, 4),
                                 Fixed(front_ape.max, 4), Fixed(front_ape.path_length, 3)});
      trajectory_rows.push_back({"keyframes, final (after GBA)", std::to_string(kf_ape.poses), Fixed(kf_ape.rmse, 4),
                                 Fixed(kf_ape.max, 4), Fixed(kf_ape.path_length, 3)});
      alignment = PoseAlignment(kf_est, kf_gt, with_scale);
      aligned = true;
    }
    for (size_t i = 0; i < gt_poses_.size(); ++i) {
      report->ground_truth_path.push_back(gt_poses_[i].Inverse().translation());
      report->estimated_path.push_back(frames_ape.alignment * estimate_with_gt_[i].Inverse().translation());
    }
  }
  table += "\n" + Table::FromRows(trajectory_rows).Markdown();
  report->tables.push_back({"Trajectory", trajectory_rows});

  std::vector<std::vector<std::string>> mesh_rows = {{"mesh (F-score at " + Fixed(options_.mesh_threshold * 100, 0) + " cm)",
                                                       "accuracy (m)", "completion (m)", "precision", "recall", "F-score"}};
  const PinholeCamera overview = camera_.Resized(640, 480);
  if (!run_.ground_truth_mesh.empty() && aligned && !mesh.empty()) {
    const Mesh gt_mesh = ReadMesh(run_.ground_truth_mesh);
    const Mesh est = TransformMesh(std::move(mesh), alignment.R, alignment.t, alignment.scale);  // in place
    std::vector<const KeyframeTruth*> seen;
    for (const auto& [id, T_final] : finals_) {
      const KeyframeTruth& truth = truth_.at(id);
      if (truth.T_gt && !truth.ground_truth.empty()) seen.push_back(&truth);
    }
    const PinholeCamera& net_camera = mapper_->network_camera();
    const cv::Size net_size = mapper_->network_size();
    const double near = 2 * options_.mesh_threshold;
    const auto visible = [&](const Eigen::Vector3d& x) {
      for (const KeyframeTruth* kf : seen) {
        const Eigen::Vector3d c = *kf->T_gt * x;
        if (c.z() <= 1e-3) continue;
        const Eigen::Vector2d uv = net_camera.Project(c);
        const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
        if (u < 0 || v < 0 || u >= net_size.width || v >= net_size.height) continue;
        const float g = kf->ground_truth.at<float>(v, u);
        if (g > 0 && std::abs(c.z() - g) < near) return true;
      }
      return false;
    };
    const MeshMetrics m = CompareMeshes(est, gt_mesh, options_.mesh_threshold, options_.mesh_samples, 0, visible);
    (*metrics)["mesh"] = {{"accuracy", m.accuracy}, {"completion", m.completion}, {"precision", m.precision},
                          {"recall", m.recall}, {"fscore", m.fscore}, {"threshold", m.threshold},
                          {"ground_truth", run_.ground_truth_mesh}};
    mesh_rows.push_back({"TSDF of the final depths", Fixed(m.accuracy, 4), Fixed(m.completion, 4), Fixed(m.precision, 3),
                         Fixed(m.recall, 3), Fixed(m.fscore, 3)});
    const Json& coverage = (*metrics)["coverage"];
    table += "\n" + Table::FromRows(mesh_rows).Markdown() + "Of the keyframes' pixels with ground truth, the map points cover " +
             Fixed(100 * coverage["map_points"].get<double>(), 1) + " %, the confident pixels " +
             Fixed(100 * coverage["confident"].get<double>(), 1) + " %, the fused ones " +
             Fixed(100 * coverage["fused"].get<double>(), 1) + " % (slam.fusion.weighting = " + options_.fusion.weighting +
             "); the mesh covers " + Fixed(100 * m.recall, 1) + " % of the ground-truth surface the keyframes saw (recall at " +
             Fixed(options_.mesh_threshold * 100, 0) + " cm).\n";
    // The estimate and the ground truth side by side, from two opposite corners framed on the
    // ground truth (the same viewpoints for both).
    std::vector<cv::Mat> tiles;
    for (const double azimuth : {45.0, 225.0}) {
      const Pose view = OverviewPose(gt_mesh, overview, {0, 0, 1}, azimuth);
      const std::string corner = " (view from " + Fixed(azimuth, 0) + " deg)";
      tiles.push_back(LabelledTile(RenderMesh(est, overview, view, /*cull_back_faces=*/true), "TSDF mesh" + corner));
      tiles.push_back(LabelledTile(RenderMesh(gt_mesh, overview, view, /*cull_back_faces=*/true), "ground truth" + corner));
    }
    report->mesh_picture = MakeMontage(tiles, 2);
  } else if (!mesh.empty()) {
    report->mesh_picture = RenderMesh(mesh, overview, OverviewPose(mesh, overview, {0, 0, 1}));
  }
  report->tables.push_back({"Mesh", mesh_rows});
  return table;
}

SlamSummary SlamSession::WriteOutputs(const SolveSummary& gba, bool run_gba, const Timer& total) {
  const std::string& mode = options_.frontend.mode;
  const double min_conf = options_.optimizer.min_confidence;
  const DenseMapper::Stats& stats = mapper_->stats();
  const Timer mesh_timer;
  Mesh mesh = mapper_->ExtractMesh();
  if (!mesh.empty()) WriteMesh(dir_ + "/mesh.ply", mesh);
  clock_.Add("mesh extraction", mesh_timer.ElapsedSeconds());

  WriteTumTrajectory(dir_ + "/trajectory.txt", trajectory_,
                     "bbc slam: every tracked frame, timestamp tx ty tz qx qy qz qw (camera to world)");
  WriteFileAtomic(dir_ + "/keyframes.txt",
                  "# bbc slam: keyframes with a dense depth, final poses (camera to world)\n" + keyframe_lines_);
  Json metrics;
  metrics["mode"] = mode;
  metrics["frames"] = static_cast<int64_t>(frames_);
  // Frames the sequence's reader dropped (TUM: rgb.txt stamps without a depth image within
  // data.association_tolerance), also warned about when the run starts.
  metrics["frames_dropped_by_reader"] = static_cast<int64_t>(sequence_.skipped());
  metrics["keyframes"] = keyframes_;
  metrics["dense_keyframes"] = stats.dense;
  metrics["skipped_keyframes"] = skipped_without_points_ + stats.skipped;
  // AddKeyframe calls that waited for a full inference queue (the tracker waited).
  metrics["inference_queue_full"] = stats.blocked;
  metrics["lost_frames"] = lost_frames_;
  // rgbd: frames the features could not track, posed by the dense alignment (not lost).
  metrics["dense_tracked_frames"] = odometry_.dense_tracked_count();
  metrics["frames_before_tracking"] = skipped_frames_;
  metrics["segments"] = odometry_.segments();
  metrics["map_points"] = static_cast<int64_t>(odometry_.points().size());
  metrics["marginalized"] = mapper_->optimizer().num_marginalized();
  metrics["confidence_threshold"] = min_conf;
  const auto mean = [](const std::vector<double>& v) {
    double sum = 0;
    for (double x : v) sum += x;
    return v.empty() ? 0.0 : sum / v.size();
  };
  const double confident_share = mean(confident_shares_);
  metrics["confident_share"] = confident_share;
  metrics["coverage"] = {{"map_points", mean(point_shares_)}, {"confident", confident_share}, {"fused", mean(fused_shares_)}};
  if (!map_scales_.empty()) {
    std::vector<double> sorted = map_scales_;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    const double average = mean(map_scales_);
    double variance = 0;
    for (double v : map_scales_) variance += (v - average) * (v - average) / map_scales_.size();
    metrics["map_scale"] = {{"per_keyframe", map_scales_},
                            {"median", median},
                            {"spread", std::sqrt(variance) / median},  // standard deviation / median
                            {"range", (sorted.back() - sorted.front()) / median}};
  }
  metrics["gba"] = run_gba ? (gba.ok ? std::string("ok") : "failed: " + gba.message)
                            : std::string(options_.global_ba ? "skipped (gt-pose: the poses are the ground truth)" : "off");
  ReportData report;
  std::string table = DepthTable(&metrics, &report.table_rows);
  table += TrajectoryAndMeshTables(&metrics, &report, std::move(mesh));
  if (metrics.contains("map_scale") && metrics.contains("ape") && metrics["ape"].contains("frames")) {
    // The map's depth scale against its translations' (the trajectory's alignment scale, 1
    // in SE(3)): 1 when the monocular map is self-consistent.
    const double trajectory_scale = metrics["ape"]["frames"]["scale"].get<double>();
    if (trajectory_scale > 0) {
      metrics["map_scale"]["depth_vs_trajectory"] = metrics["map_scale"]["median"].get<double>() / trajectory_scale;
    }
  }

  const double seconds = total.ElapsedSeconds();
  // Our stages first (tracking), then the mapper's, then ours after the sequence.
  const std::vector<std::pair<std::string, double>> ours = clock_.Totals();
  std::vector<std::pair<std::string, double>> timings = {ours.front()};
  for (const auto& t : mapper_->Timings()) timings.push_back(t);
  for (size_t k = 1; k < ours.size(); ++k) timings.push_back(ours[k]);
  std::vector<std::vector<std::string>> timing_rows = {{"stage", "total (s)", "per keyframe (ms)"}};
  for (const auto& [stage, s] : timings) {
    metrics["timing_s"][stage] = s;
    timing_rows.push_back({stage, Fixed(s, 3), Fixed(1e3 * s / std::max(1, keyframes_), 1)});
  }
  metrics["timing_s"]["total"] = seconds;
  metrics["frames_per_second"] = frames_ / seconds;
  for (const auto& [frame, mib] : rss_) metrics["rss_mib"].push_back({frame, mib});
  // The process's own high-water mark so far (VmHWM: from its start, mesh and metrics included;
  // an embedding program's memory counts too).
  metrics["peak_rss_mib"] = PeakRssMiB();
  table += "\n" + std::to_string(frames_) + " frames, " + std::to_string(keyframes_) + " keyframes (" +
           std::to_string(stats.dense) + " dense), " + std::to_string(odometry_.lost_count()) + " lost, " +
           Fixed(frames_ / seconds, 1) + " frames/s\n";
  WriteJsonFile(dir_ + "/metrics.json", metrics);
  WriteFileAtomic(dir_ + "/metrics.md", table);

  const cv::Size net_size = mapper_->network_size();
  report.title = "bbc slam — " + mode;
  report.facts = {"model: " + run_.model->spec().name, "frames: " + std::to_string(frames_) + ", keyframes: " +
                  std::to_string(keyframes_) + " (" + std::to_string(stats.dense) + " with dense depth)",
                  "network input: " + std::to_string(net_size.width) + "×" + std::to_string(net_size.height) +
                      ", confidence threshold " + Fixed(min_conf, 2) + " (" + Fixed(100 * confident_share, 1) +
                      " % of the pixels pass it)",
                  "tracking lost " + std::to_string(odometry_.lost_count()) + " time(s), " +
                      std::to_string(odometry_.segments()) + " map segment(s)" +
                      (odometry_.dense_tracked_count() > 0
                           ? "; " + std::to_string(odometry_.dense_tracked_count()) + " frame(s) tracked by the dense alignment"
                           : std::string()),
                  std::string("trajectory alignment: ") + (mono_ ? "Sim(3) (Umeyama; monocular scale is free)" : "SE(3) (Umeyama)"),
                  "throughput: " + Fixed(frames_ / seconds, 1) + " frames/s"};
  report.tables.push_back({"Timing", timing_rows});
  report.strip = std::move(strip_);
  for (const Stage stage : kStages) {
    if (errors_.count(stage)) report.errors.emplace_back(StageName(stage), std::move(errors_[stage]));
  }
  report.timings = timings;
  WriteReport(dir_, report);
  staging_.Commit();

  SlamSummary summary;
  summary.metrics = metrics;
  summary.table = table;
  summary.out = staging_.final_path();
  summary.frames = static_cast<int>(frames_);
  summary.keyframes = keyframes_;
  return summary;
}

}  // namespace

SlamSummary RunSlam(const SlamRun& run, const SlamOptions& options) {
  const std::string invalid = options.Validate();
  if (!invalid.empty()) throw Error(InSection("slam", invalid));
  if (!(run.sequence != nullptr)) BBC_THROW() << "slam: no sequence";
  if (!run.model) BBC_THROW() << "slam: no network";
  size_t frames = run.sequence->size();
  if (options.max_frames > 0) frames = std::min(frames, static_cast<size_t>(options.max_frames));
  if (frames < 2) {
    BBC_THROW() << "slam: the sequence has " << frames
                << " frame(s), at least 2 are needed (an empty folder, or no associated images?)";
  }
  if (run.sequence->skipped() > 0) {
    LogWarning("slam: " + std::to_string(run.sequence->skipped()) + " frame(s) of the sequence dropped by its reader (" +
               run.sequence->kind() + ": no depth image associated with them); metrics.json counts them");
  }
  SlamSession session(run, options);
  try {
    return session.Run();
  } catch (const KeyframeDropped& e) {
    // The plug-in goes on without a keyframe it could not fit; `bbc slam` measures a model,
    // and one that fails on a keyframe ends the run (nothing written: the staging folder goes).
    BBC_THROW() << "keyframe " << e.dropped().front().first << ": " << e.dropped().front().second;
  }
}

}  // namespace bbc
