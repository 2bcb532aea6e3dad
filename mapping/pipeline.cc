#include "mapping/pipeline.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

#include "common/check.h"
#include "common/depth_fill.h"
#include "common/depth_metrics.h"
#include "common/file_util.h"
#include "common/image_io.h"
#include "common/logging.h"
#include "common/process.h"
#include "common/progress.h"
#include "common/timer.h"
#include "common/trajectory_metrics.h"
#include "data/dataset.h"
#include "mapping/report.h"

namespace bbc {

void SlamOptions::Visit(OptionsVisitor& v) {
  v.Section("frontend", frontend);
  v.Section("optimizer", optimizer);
  v.Section("pixels", pixels);
  v.Section("fusion", fusion);
  v.Field("min_sparse_points", min_sparse_points);
  v.Field("global_ba", global_ba);
  v.Field("inference_queue", inference_queue);
  v.Field("max_frames", max_frames);
  v.Field("report_keyframes", report_keyframes);
  v.Field("mesh_threshold", mesh_threshold);
  v.Field("mesh_samples", mesh_samples);
}

std::string SlamOptions::Validate() const {
  // The optimizer's and the pixel selection's own messages name the bare key.
  const auto prefixed = [](const std::string& section, const std::string& message) {
    return message.empty() ? message : "slam." + section + "." + message;
  };
  return Validator("slam")
      .Merge(frontend.Validate())
      .Merge(prefixed("optimizer", optimizer.Validate()))
      .Merge(prefixed("pixels", pixels.Validate()))
      .Merge(fusion.Validate())
      .InRange("min_sparse_points", min_sparse_points, 1, 100000)
      .InRange("inference_queue", inference_queue, 1, 64)
      .Require(max_frames == 0 || max_frames >= 2, "max_frames", max_frames, "must be 0 (every frame) or >= 2")
      .AtLeast("report_keyframes", report_keyframes, 0)
      .Require(mesh_threshold > 0 && mesh_threshold < 10, "mesh_threshold", mesh_threshold, "must be in (0, 10)")
      .InRange("mesh_samples", mesh_samples, 1000, 10000000)
      .message();
}

namespace {

// One keyframe of the dense back end, everything at the network's size.
struct KeyframeRecord {
  int64_t index = 0;
  double timestamp = 0;
  std::optional<Pose> T_gt;
  cv::Mat image, gray, ground_truth, sparse;
  std::vector<SparseDepthPoint> points;
  std::unique_ptr<BasisDepth> bases;
  // In the optimizer (bases arrived and enough points were fitted).
  bool dense = false;
  // Outputs written and fused; bases and images freed.
  bool finalized = false;
  Eigen::VectorXd w_fit, w_lba, w_final;
  Pose T_final;
};

// Seconds per stage, added from the worker thread too.
class StageClock {
 public:
  void Add(const std::string& stage, double seconds) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!seconds_.count(stage)) order_.push_back(stage);
    seconds_[stage] += seconds;
  }
  std::vector<std::pair<std::string, double>> Totals() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::pair<std::string, double>> out;
    for (const std::string& s : order_) out.emplace_back(s, seconds_.at(s));
    return out;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> order_;
  std::map<std::string, double> seconds_;
};

// A depth as it is written and fused: 0 where not confident or not positive.
cv::Mat OutputDepth(const cv::Mat& depth, const cv::Mat& confident) {
  cv::Mat out = cv::max(depth, 0);
  out.setTo(0, confident == 0);
  return out;
}

// The median of ground truth / depth over the pixels where both are positive (1 when none):
// the per-image median scaling of monocular depth evaluation.
double MedianScale(const cv::Mat& depth, const cv::Mat& ground_truth) {
  std::vector<double> ratios;
  for (int y = 0; y < depth.rows; ++y) {
    for (int x = 0; x < depth.cols; ++x) {
      const float d = depth.at<float>(y, x), g = ground_truth.at<float>(y, x);
      if (g > 1e-4f && d > 0) ratios.push_back(g / d);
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
      if (!(g > 1e-4f) || (!mask.empty() && mask.at<uint8_t>(y, x) == 0)) continue;
      out->push_back(std::abs(p - g));
    }
  }
}

// A Markdown table of `rows` (the first row is the header).
std::string MarkdownTable(const std::vector<std::vector<std::string>>& rows) {
  std::string out;
  for (size_t r = 0; r < rows.size(); ++r) {
    out += "|";
    for (const std::string& cell : rows[r]) out += " " + cell + " |";
    out += "\n";
    if (r == 0) {
      out += "|";
      for (size_t c = 0; c < rows[0].size(); ++c) out += "---|";
      out += "\n";
    }
  }
  return out;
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

}  // namespace

SlamSummary RunSlam(const SlamRun& run, const SlamOptions& options_in) {
  const std::string invalid = options_in.Validate();
  if (!invalid.empty()) throw Error(invalid);
  SlamOptions options = options_in;
  if (!(run.sequence != nullptr)) BBC_THROW() << "slam: no sequence";
  if (!(run.predict != nullptr)) BBC_THROW() << "slam: no network";
  const Dataset& sequence = *run.sequence;
  size_t frames = sequence.size();
  if (options.max_frames > 0) frames = std::min(frames, static_cast<size_t>(options.max_frames));
  if (frames < 2) {
    BBC_THROW() << "slam: the sequence has " << frames
                << " frame(s), at least 2 are needed (an empty folder, or no associated images?)";
  }
  if (sequence.skipped() > 0) {
    LogWarning("slam: " + std::to_string(sequence.skipped()) + " frame(s) of the sequence dropped by its reader (" +
               sequence.kind() + ": no depth image associated with them); metrics.json counts them");
  }
  const std::string& mode = options.frontend.mode;
  // mono: the map's scale is free (docs/design.md, "SLAM integration").
  const bool mono = mode == "mono";
  Timer total;
  StageClock clock;

  // The first frame fixes the camera and the network's size.
  Frame first = sequence.Get(0);
  const PinholeCamera camera = first.camera;
  const cv::Size image_size(camera.width(), camera.height());
  const cv::Size net_size = run.network_size.empty() ? image_size : run.network_size;
  const PinholeCamera net_camera = camera.Resized(net_size.width, net_size.height);
  const double sx = static_cast<double>(net_size.width) / image_size.width;
  const double sy = static_cast<double>(net_size.height) / image_size.height;
  // An image pixel in the network's input (pixel centres map as PinholeCamera::Resized's).
  const auto to_network = [sx, sy](const Eigen::Vector2d& uv) {
    return Eigen::Vector2d((uv.x() + 0.5) * sx - 0.5, (uv.y() + 0.5) * sy - 0.5);
  };
  const double min_conf = options.optimizer.min_confidence;

  StagingDir staging(run.out, run.overwrite);
  const std::string dir = staging.path();
  for (const char* sub : {"depth/sparse", "depth/fit", "depth/lba", "depth/gba", "confidence"}) {
    CreateDirectories(dir + "/" + sub);
  }

  Odometry odometry(options.frontend, camera);
  // The network on its own thread; its time is measured there.
  InferenceWorker worker(
      [&](int64_t id, const cv::Mat& gray, const cv::Mat& sparse) {
        Timer t;
        BasisDepth out = run.predict(id, gray, sparse);
        clock.Add("inference", t.ElapsedSeconds());
        return out;
      },
      static_cast<size_t>(options.inference_queue));
  DepthWeightOptimizer optimizer(options.optimizer);

  std::vector<std::unique_ptr<KeyframeRecord>> keyframes;

  std::deque<KeyframeRecord*> pending;
  std::vector<StampedPose> trajectory;
  std::vector<Pose> estimate_with_gt, gt_poses;
  int skipped_keyframes = 0, lost_frames = 0, skipped_frames = 0;
  std::vector<std::pair<int64_t, double>> rss;
  int num_bases = 0;

  // Depth per stage, masked outputs, metrics against the ground truth, fusion: once a
  // keyframe's estimate is final (it left the window with marginalization, or at the end),
  // after which its bases and images are freed, so memory does not grow with the keyframes.
  const std::vector<std::string> stages = {"Sp", "nearest fill", "linear fill", "network fit", "after LBA", "after GBA"};
  std::map<std::string, std::vector<DepthMetrics>> all, confident;
  std::map<std::string, std::vector<float>> errors;
  std::vector<double> confident_shares;
  // The map's depth scale per keyframe: the median of ground truth / map-point depth (1 in
  // rgbd; in mono the monocular map's scale, whose spread over the keyframes is its
  // inconsistency: issue 26).
  std::vector<double> map_scales;
  std::vector<ReportKeyframe> strip;
  // Strip keyframes evenly over the sequence's frames.
  const int64_t strip_step = options.report_keyframes > 0 ? std::max<int64_t>(1, frames / options.report_keyframes) : 0;
  int64_t next_strip_frame = 0;
  TsdfFusion fusion(options.fusion);
  double fusion_seconds = 0;
  std::string keyframe_lines;
  const auto finalize = [&](KeyframeRecord& kf) {
    const BasisDepth& b = *kf.bases;
    const cv::Mat mask = b.ConfidenceMask(min_conf);
    std::map<std::string, cv::Mat> depth;
    depth["nearest fill"] = FillSparseDepth(kf.sparse, FillKind::kNearest);
    depth["linear fill"] = FillSparseDepth(kf.sparse, FillKind::kLinear);
    depth["network fit"] = b.Depth(kf.w_fit);
    depth["after LBA"] = b.Depth(kf.w_lba);
    depth["after GBA"] = b.Depth(kf.w_final);
    char name[32];
    std::snprintf(name, sizeof(name), "%06lld.png", static_cast<long long>(kf.index));
    WriteDepthPng(dir + "/depth/sparse/" + name, kf.sparse, 1000.0);
    const cv::Mat final_depth = OutputDepth(depth["after GBA"], mask);
    WriteDepthPng(dir + "/depth/fit/" + name, OutputDepth(depth["network fit"], mask), 1000.0);
    WriteDepthPng(dir + "/depth/lba/" + name, OutputDepth(depth["after LBA"], mask), 1000.0);
    WriteDepthPng(dir + "/depth/gba/" + name, final_depth, 1000.0);
    if (b.has_confidence()) WriteImage(dir + "/confidence/" + name, ColorizeConfidence(b.confidence));
    keyframe_lines += ToTumLine({kf.timestamp, kf.T_final}) + "\n";
    if (!kf.ground_truth.empty()) {
      // mono: each stage's depth scaled by its median ratio to the ground truth before it
      // is compared (median scaling; the map's scale is free).
      const double map_scale = MedianScale(kf.sparse, kf.ground_truth);
      if (cv::countNonZero(kf.sparse > 0) > 0) map_scales.push_back(map_scale);
      const cv::Mat sparse = mono ? kf.sparse * map_scale : kf.sparse;
      if (mono) {
        for (auto& [stage, d] : depth) d = d * MedianScale(d, kf.ground_truth);
      }
      const int valid = cv::countNonZero(kf.ground_truth > 1e-4f);
      if (valid > 0) confident_shares.push_back(cv::countNonZero((kf.ground_truth > 1e-4f) & mask) / double(valid));
      all["Sp"].push_back(ComputeDepthMetrics(sparse, kf.ground_truth, sparse > 0));
      confident["Sp"].push_back(all["Sp"].back());
      CollectErrors(sparse, kf.ground_truth, sparse > 0, &errors["Sp"]);
      for (const auto& [stage, d] : depth) {
        all[stage].push_back(ComputeDepthMetrics(d, kf.ground_truth));
        confident[stage].push_back(ComputeDepthMetrics(d, kf.ground_truth, mask));
        if (stage != "nearest fill") CollectErrors(d, kf.ground_truth, cv::Mat(), &errors[stage]);
      }
    }
    // Fusion of the final depths (confident pixels only) at the final poses.
    Timer fusion_timer;
    fusion.Integrate(kf.image, final_depth, net_camera, kf.T_final);
    fusion_seconds += fusion_timer.ElapsedSeconds();
    if (strip_step > 0 && kf.index >= next_strip_frame && static_cast<int>(strip.size()) < options.report_keyframes) {
      strip.push_back({kf.index, kf.image, kf.points, b.confidence, depth["network fit"], depth["after GBA"],
                       kf.ground_truth, mask});
      next_strip_frame = kf.index + strip_step;
    }
    // What is left: the pose, the ground truth (for the mesh metrics' visibility).
    kf.bases.reset();
    kf.image.release();
    kf.gray.release();
    kf.sparse.release();
    kf.points.clear();
    kf.finalized = true;
  };
  // With marginalization, a keyframe that left the window is never solved again.
  const auto finalize_left = [&] {
    if (!options.optimizer.marginalize) return;
    const std::vector<int64_t> window = optimizer.window_ids();
    for (auto& kf : keyframes) {
      if (!kf->dense || kf->finalized || std::count(window.begin(), window.end(), kf->index)) continue;
      const Keyframe& k = optimizer.keyframe(kf->index);
      kf->w_lba = k.weights;
      kf->w_final = k.weights;
      kf->T_final = k.T_cam_world;
      finalize(*kf);
    }
  };


  // Map points for the optimizer: the front end's, observations in network pixels.
  const auto map_points = [&] {
    std::vector<MapPoint> points;
    points.reserve(odometry.points().size());
    for (const FrontendPoint& p : odometry.points()) {
      MapPoint m;
      m.position = p.position;
      for (const auto& [kf, uv] : p.observations) {
        m.observations.emplace_back(kf, to_network(uv));
      }
      points.push_back(std::move(m));
    }
    return points;
  };

  // A keyframe whose bases arrived: the single-frame fit, into the window, LBA.
  const auto add_to_optimizer = [&](KeyframeRecord& kf) {
    const BasisDepth& b = *kf.bases;
    if (!(b.size() == net_size))
      BBC_THROW() << "keyframe " << kf.index << ": the network returned " << b.size().width << "x" << b.size().height
                  << " bases for a " << net_size.width << "x" << net_size.height << " input";
    if (num_bases == 0) num_bases = b.num_bases();
    BBC_CHECK_EQ(b.num_bases(), num_bases) << "keyframe " << kf.index << ": number of bases changed";
    WeightFitOptions fit;
    fit.min_confidence = min_conf;
    WeightFit w;
    try {
      w = FitWeights(b, kf.points, fit);
    } catch (const Error& e) {
      ++skipped_keyframes;
      LogWarning("keyframe " + std::to_string(kf.index) + ": no dense depth (" + e.what() + ")");
      return;
    }
    if (w.used < std::max(options.min_sparse_points, num_bases)) {
      ++skipped_keyframes;
      return;
    }
    kf.w_fit = w.weights;
    Keyframe k;
    k.id = kf.index;
    k.T_cam_world = odometry.KeyframePose(kf.index);  // refined by the front end's local BA (mono)
    k.basis_depth = kf.bases.get();
    k.camera = net_camera;
    k.weights = w.weights;
    PixelSelectionOptions pixels = options.pixels;
    pixels.seed = static_cast<uint64_t>(kf.index);
    for (const Eigen::Vector2i& p : SelectPixels(kf.gray, pixels, b.confidence)) k.samples.emplace_back(p.cast<double>());
    Timer t;
    optimizer.SetMapPoints(map_points());
    optimizer.AddKeyframe(k);
    clock.Add("marginalization", t.ElapsedSeconds());
    kf.dense = true;
    t.Restart();
    const SolveSummary s = optimizer.LocalBundleAdjust();
    clock.Add("LBA", t.ElapsedSeconds());
    if (!s.ok && s.termination != "nothing to do") LogWarning("keyframe " + std::to_string(kf.index) + ": LBA " + s.message);
    finalize_left();
  };
  const auto collect = [&](bool block) {
    while (!pending.empty()) {
      KeyframeRecord& kf = *pending.front();
      std::optional<BasisDepth> b;
      if (block) {
        b = worker.Wait(kf.index);
      } else {
        b = worker.Poll(kf.index);
        if (!b) return;
      }
      kf.bases = std::make_unique<BasisDepth>(std::move(*b));
      pending.pop_front();
      add_to_optimizer(kf);
    }
  };

  {
    ProgressBar progress("slam " + mode, static_cast<int64_t>(frames), "frames");
    for (size_t i = 0; i < frames; ++i) {
      Frame frame = i == 0 ? std::move(first) : sequence.Get(i);
      const std::string source = "frame " + std::to_string(i) + " (" + frame.id + ")";
      if (!(frame.camera == camera)) BBC_THROW() << source << ": the camera changed within the sequence";
      if (mode == "gt-pose" && !frame.T_cam_world) {
        BBC_THROW() << source << ": no ground-truth pose (gt-pose mode needs one for every frame)";
      }
      if (mode == "rgbd" && frame.depth.empty()) {
        BBC_THROW() << source << ": no depth image (rgbd mode needs one for every frame)";
      }
      const cv::Mat gray = ToGray(frame.image);
      Timer t;
      const FrameResult r = odometry.Process(gray, frame.depth, frame.T_cam_world, frame.timestamp);
      clock.Add("tracking", t.ElapsedSeconds());
      if (!r.initialized) {
        ++skipped_frames;
        progress.Advance();
        continue;
      }
      lost_frames += r.lost;
      trajectory.push_back({frame.timestamp, r.T_cam_world});
      if (frame.T_cam_world) {
        estimate_with_gt.push_back(r.T_cam_world);
        gt_poses.push_back(*frame.T_cam_world);
      }
      if (r.keyframe) {
        auto kf = std::make_unique<KeyframeRecord>();
        kf->index = static_cast<int64_t>(i);
        kf->timestamp = frame.timestamp;
        kf->T_gt = frame.T_cam_world;
        cv::Mat bgr = frame.image.channels() == 3 ? frame.image : cv::Mat();
        if (bgr.empty()) cv::cvtColor(frame.image, bgr, cv::COLOR_GRAY2BGR);
        cv::resize(bgr, kf->image, net_size, 0, 0, cv::INTER_AREA);
        cv::resize(gray, kf->gray, net_size, 0, 0, cv::INTER_AREA);
        if (!frame.depth.empty()) cv::resize(frame.depth, kf->ground_truth, net_size, 0, 0, cv::INTER_NEAREST);
        // The sparse input: the depths of the map points this keyframe observes.
        kf->sparse = cv::Mat::zeros(net_size, CV_32F);
        for (const FrontendPoint& p : odometry.points()) {
          for (const auto& [index, uv] : p.observations) {
            if (index != kf->index) continue;
            const double z = (r.T_cam_world * p.position).z();
            const Eigen::Vector2d p_net = to_network(uv);
            const int x = static_cast<int>(std::lround(p_net.x())), y = static_cast<int>(std::lround(p_net.y()));
            if (!(z > 0) || x < 0 || y < 0 || x >= net_size.width || y >= net_size.height) continue;
            if (kf->sparse.at<float>(y, x) > 0) continue;  // first point wins, as in training
            kf->sparse.at<float>(y, x) = static_cast<float>(z);
            kf->points.push_back({static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
          }
        }
        if (static_cast<int>(kf->points.size()) < options.min_sparse_points) {
          ++skipped_keyframes;
        } else {
          t.Restart();
          worker.Submit(kf->index, kf->gray, kf->sparse);  // blocks only when the queue is full
          clock.Add("waiting for the network", t.ElapsedSeconds());
          pending.push_back(kf.get());
        }
        keyframes.push_back(std::move(kf));
      }
      collect(false);
      // Resident memory at every tenth of the sequence (flat when keyframes are freed).
      if ((i + 1) % std::max<size_t>(1, frames / 10) == 0) rss.push_back({static_cast<int64_t>(i + 1), CurrentRssMiB()});
      progress.Advance();
    }
  }
  collect(true);
  if (trajectory.empty()) {
    BBC_THROW() << "frames 0-" << frames - 1 << ": tracking never started (every frame had fewer than "
                << "slam.frontend.min_inliers = " << options.frontend.min_inliers
                << " usable corners); is the sequence textureless?";
  }

  // "After LBA": every keyframe's estimate before GBA (left keyframes keep their last one).
  std::vector<KeyframeRecord*> dense;
  for (auto& kf : keyframes) {
    if (!kf->dense) continue;
    dense.push_back(kf.get());
    if (kf->finalized) continue;
    const Keyframe& k = optimizer.keyframe(kf->index);
    kf->w_lba = k.weights;
    kf->w_final = k.weights;
    kf->T_final = k.T_cam_world;
  }
  if (dense.empty()) {
    BBC_THROW() << "sequence: no keyframe got a dense depth (" << keyframes.size() << " keyframes, "
                << skipped_keyframes << " with fewer than slam.min_sparse_points = " << options.min_sparse_points
                << " map-point depths)";
  }
  SolveSummary gba;
  // gt-pose: the poses are the ground truth, and GBA would only move them (it solves poses).
  const bool run_gba = options.global_ba && mode != "gt-pose";
  if (run_gba) {
    Timer t;
    optimizer.SetMapPoints(map_points());
    gba = optimizer.GlobalBundleAdjust(/*with_points=*/true);
    clock.Add("GBA", t.ElapsedSeconds());
    if (gba.ok) {
      for (KeyframeRecord* kf : dense) {
        if (kf->finalized) continue;
        const Keyframe& k = optimizer.keyframe(kf->index);
        kf->w_final = k.weights;
        kf->T_final = k.T_cam_world;
      }
    } else {
      LogWarning("GBA: " + gba.message + " (keeping the LBA estimate)");
    }
  }

  for (KeyframeRecord* kf : dense) {
    if (!kf->finalized) finalize(*kf);
  }
  clock.Add("fusion", fusion_seconds);
  const Timer mesh_timer;
  const Mesh mesh = fusion.ExtractMesh();
  if (!mesh.empty()) WriteMesh(dir + "/mesh.ply", mesh);
  clock.Add("mesh extraction", mesh_timer.ElapsedSeconds());

  // Trajectory outputs and APE (SE(3) alignment; Sim(3) in mono, where the scale is free).
  WriteTumTrajectory(dir + "/trajectory.txt", trajectory,
                     "bbc slam: every tracked frame, timestamp tx ty tz qx qy qz qw (camera to world)");
  WriteFileAtomic(dir + "/keyframes.txt",
                  "# bbc slam: keyframes with a dense depth, final poses (camera to world)\n" + keyframe_lines);
  const bool with_scale = mono;
  Json metrics;
  metrics["mode"] = mode;
  metrics["frames"] = static_cast<int64_t>(frames);
  // Frames the sequence's reader dropped (TUM: rgb.txt stamps without a depth image within
  // data.association_tolerance), also warned about when the run starts.
  metrics["frames_dropped_by_reader"] = static_cast<int64_t>(sequence.skipped());
  metrics["keyframes"] = static_cast<int64_t>(keyframes.size());
  metrics["dense_keyframes"] = static_cast<int64_t>(dense.size());
  metrics["skipped_keyframes"] = skipped_keyframes;
  metrics["lost_frames"] = lost_frames;
  metrics["frames_before_tracking"] = skipped_frames;
  metrics["segments"] = odometry.segments();
  metrics["map_points"] = static_cast<int64_t>(odometry.points().size());
  metrics["marginalized"] = optimizer.num_marginalized();
  metrics["confidence_threshold"] = min_conf;
  double confident_share = 0;
  for (double c : confident_shares) confident_share += c / confident_shares.size();
  metrics["confident_share"] = confident_share;
  if (!map_scales.empty()) {
    std::vector<double> sorted = map_scales;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    double mean = 0, variance = 0;
    for (double v : map_scales) mean += v / map_scales.size();
    for (double v : map_scales) variance += (v - mean) * (v - mean) / map_scales.size();
    metrics["map_scale"] = {{"per_keyframe", map_scales},
                            {"median", median},
                            {"spread", std::sqrt(variance) / median},  // standard deviation / median
                            {"range", (sorted.back() - sorted.front()) / median}};
  }
  metrics["gba"] = run_gba ? (gba.ok ? std::string("ok") : "failed: " + gba.message)
                            : std::string(options.global_ba ? "skipped (gt-pose: the poses are the ground truth)" : "off");
  std::vector<std::vector<std::string>> rows = {
      {"stage", "RMSE (m)", "MAE (m)", "δ1", "RMSE confident (m)", "δ1 confident", "× linear fill"}};
  std::string table;
  if (!all.empty()) {
    const double linear = AverageMetrics(all["linear fill"]).rmse;
    for (const std::string& stage : stages) {
      const DepthMetrics a = AverageMetrics(all[stage]), c = AverageMetrics(confident[stage]);
      Json j;
      j["all"] = MetricsToJson(a);
      j["confident"] = MetricsToJson(c);
      metrics["depth"][stage] = j;
      std::vector<std::string> row = {stage, Fixed(a.rmse, 4), Fixed(a.mae, 4), Fixed(a.delta1, 3),
                                      stage == "Sp" ? "–" : Fixed(c.rmse, 4), stage == "Sp" ? "–" : Fixed(c.delta1, 3),
                                      stage == "Sp" ? "–" : Fixed(a.rmse / linear, 3)};
      rows.push_back(row);
    }
    table = MarkdownTable(rows) + "\nConfident pixels: " + Fixed(100 * confident_share, 1) + " % of the pixels with ground truth (C ≥ " +
             Fixed(min_conf, 2) + ").\n";
    if (mono) {
      table += "Monocular: each stage's depth of a keyframe is scaled by its median ratio to the ground truth before it is "
               "compared (median scaling; the map's scale is free).\n";
    }
    metrics["depth_scaling"] = mono ? "median ratio to the ground truth per keyframe and stage" : "none";
  } else {
    table = MarkdownTable({rows[0], {"(no ground-truth depth in this sequence)", "", "", "", "", "", ""}});
  }

  ReportData report;
  std::vector<std::vector<std::string>> trajectory_rows = {{"trajectory", "poses", "APE RMSE (m)", "APE max (m)", "path (m)"}};
  Similarity alignment;
  bool aligned = false;
  if (gt_poses.size() >= 3) {
    const ApeResult frames_ape = ComputeApe(estimate_with_gt, gt_poses, with_scale);
    metrics["ape"]["frames"] = {{"rmse", frames_ape.rmse}, {"mean", frames_ape.mean}, {"max", frames_ape.max},
                                {"poses", frames_ape.poses}, {"path_length", frames_ape.path_length},
                                {"alignment", with_scale ? "Sim(3)" : "SE(3)"}};
    trajectory_rows.push_back({"every frame (front end)", std::to_string(frames_ape.poses), Fixed(frames_ape.rmse, 4),
                               Fixed(frames_ape.max, 4), Fixed(frames_ape.path_length, 3)});
    std::vector<Pose> kf_est, kf_gt;
    for (KeyframeRecord* kf : dense) {
      if (!kf->T_gt) continue;
      kf_est.push_back(kf->T_final);
      kf_gt.push_back(*kf->T_gt);
    }
    if (kf_est.size() >= 3) {
      const ApeResult kf_ape = ComputeApe(kf_est, kf_gt, with_scale);
      metrics["ape"]["keyframes_final"] = {{"rmse", kf_ape.rmse}, {"max", kf_ape.max}, {"poses", kf_ape.poses}};
      trajectory_rows.push_back({"keyframes, final (after GBA)", std::to_string(kf_ape.poses), Fixed(kf_ape.rmse, 4),
                                 Fixed(kf_ape.max, 4), Fixed(kf_ape.path_length, 3)});
      alignment = PoseAlignment(kf_est, kf_gt, with_scale);
      aligned = true;
    }
    for (size_t i = 0; i < gt_poses.size(); ++i) {
      report.ground_truth_path.push_back(gt_poses[i].Inverse().translation());
      report.estimated_path.push_back(frames_ape.alignment * estimate_with_gt[i].Inverse().translation());
    }
  }
  table += "\n" + MarkdownTable(trajectory_rows);

  // Mesh metrics (NICE-SLAM's protocol) in the ground truth's world, over what the keyframes saw.
  std::vector<std::vector<std::string>> mesh_rows = {{"mesh (F-score at " + Fixed(options.mesh_threshold * 100, 0) + " cm)",
                                                       "accuracy (m)", "completion (m)", "precision", "recall", "F-score"}};
  if (!run.ground_truth_mesh.empty() && aligned && !mesh.empty()) {
    const Mesh gt_mesh = ReadMesh(run.ground_truth_mesh);
    const Mesh est = TransformMesh(mesh, alignment.R, alignment.t, alignment.scale);
    std::vector<const KeyframeRecord*> seen;
    for (KeyframeRecord* kf : dense) {
      if (kf->T_gt && !kf->ground_truth.empty()) seen.push_back(kf);
    }
    const double near = 2 * options.mesh_threshold;
    const auto visible = [&](const Eigen::Vector3d& x) {
      for (const KeyframeRecord* kf : seen) {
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
    const MeshMetrics m = CompareMeshes(est, gt_mesh, options.mesh_threshold, options.mesh_samples, 0, visible);
    metrics["mesh"] = {{"accuracy", m.accuracy}, {"completion", m.completion}, {"precision", m.precision},
                       {"recall", m.recall}, {"fscore", m.fscore}, {"threshold", m.threshold},
                       {"ground_truth", run.ground_truth_mesh}};
    mesh_rows.push_back({"TSDF of the final depths", Fixed(m.accuracy, 4), Fixed(m.completion, 4), Fixed(m.precision, 3),
                         Fixed(m.recall, 3), Fixed(m.fscore, 3)});
    table += "\n" + MarkdownTable(mesh_rows);
    report.mesh_picture = RenderMesh(est, camera.Resized(640, 480), OverviewPose(est, camera.Resized(640, 480), {0, 0, 1}));
  } else if (!mesh.empty()) {
    report.mesh_picture = RenderMesh(mesh, camera.Resized(640, 480), OverviewPose(mesh, camera.Resized(640, 480), {0, 0, 1}));
  }

  const double seconds = total.ElapsedSeconds();
  auto timings = clock.Totals();
  std::vector<std::vector<std::string>> timing_rows = {{"stage", "total (s)", "per keyframe (ms)"}};
  for (const auto& [stage, s] : timings) {
    metrics["timing_s"][stage] = s;
    timing_rows.push_back({stage, Fixed(s, 3), Fixed(1e3 * s / std::max<size_t>(1, keyframes.size()), 1)});
  }
  metrics["timing_s"]["total"] = seconds;
  metrics["frames_per_second"] = frames / seconds;
  for (const auto& [frame, mib] : rss) metrics["rss_mib"].push_back({frame, mib});
  // The process's own high-water mark so far (VmHWM: from its start, mesh and metrics included;
  // an embedding program's memory counts too).
  metrics["peak_rss_mib"] = PeakRssMiB();
  table += "\n" + std::to_string(frames) + " frames, " + std::to_string(keyframes.size()) + " keyframes (" +
           std::to_string(dense.size()) + " dense), " + std::to_string(odometry.lost_count()) + " lost, " +
           Fixed(frames / seconds, 1) + " frames/s\n";
  WriteJsonFile(dir + "/metrics.json", metrics);
  WriteFileAtomic(dir + "/metrics.md", table);

  report.title = "bbc slam — " + mode;
  report.facts = {"model: " + run.model_name, "frames: " + std::to_string(frames) + ", keyframes: " +
                  std::to_string(keyframes.size()) + " (" + std::to_string(dense.size()) + " with dense depth)",
                  "network input: " + std::to_string(net_size.width) + "×" + std::to_string(net_size.height) +
                      ", confidence threshold " + Fixed(min_conf, 2) + " (" + Fixed(100 * confident_share, 1) +
                      " % of the pixels pass it)",
                  "tracking lost " + std::to_string(odometry.lost_count()) + " time(s), " +
                      std::to_string(odometry.segments()) + " map segment(s)",
                  std::string("trajectory alignment: ") + (with_scale ? "Sim(3) (Umeyama; monocular scale is free)" : "SE(3) (Umeyama)"),
                  "throughput: " + Fixed(frames / seconds, 1) + " frames/s"};
  report.table_rows = rows;
  report.tables = {{"Trajectory", trajectory_rows}, {"Mesh", mesh_rows}, {"Timing", timing_rows}};
  report.strip = std::move(strip);
  for (const std::string& stage : stages) {
    if (errors.count(stage)) report.errors.emplace_back(stage, std::move(errors[stage]));
  }
  report.timings = timings;
  WriteReport(dir, report);
  staging.Commit();

  SlamSummary summary;
  summary.metrics = metrics;
  summary.table = table;
  summary.out = staging.final_path();
  summary.frames = static_cast<int>(frames);
  summary.keyframes = static_cast<int>(keyframes.size());
  return summary;
}

}  // namespace bbc
