#include "frontend/odometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <sstream>
#include <limits>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "common/check.h"
#include "common/enum_names.h"
#include "frontend/odometry_state.h"

namespace bbc {

void FrontendOptions::Visit(OptionsVisitor& v) {
  v.Field("mode", mode);
  v.Section("tracker", tracker);
  v.Field("min_inliers", min_inliers);
  v.Field("max_init_frames", max_init_frames);
  v.Field("dense_fallback", dense_fallback);
  v.Field("ransac_px", ransac_px);
  v.Field("keyframe_translation", keyframe_translation);
  v.Field("keyframe_rotation_deg", keyframe_rotation_deg);
  v.Field("keyframe_tracked_ratio", keyframe_tracked_ratio);
  v.Field("keyframe_max_gap", keyframe_max_gap);
  v.Field("min_depth", min_depth);
  v.Field("depth_edge_ratio", depth_edge_ratio);
  v.Field("max_depth", max_depth);
  v.Field("min_parallax_deg", min_parallax_deg);
  v.Field("realign_px", realign_px);
  v.Field("mono_init_parallax_deg", mono_init_parallax_deg);
  v.Field("mono_scene_depth", mono_scene_depth);
  v.Field("local_ba_window", local_ba_window);
  v.Field("local_ba_iterations", local_ba_iterations);
}

namespace {

constexpr EnumName<FrontendMode> kModeNames[] = {
    {FrontendMode::kRgbd, "rgbd"}, {FrontendMode::kGtPose, "gt-pose"}, {FrontendMode::kMono, "mono"}};

}  // namespace

const char* FrontendModeName(FrontendMode mode) { return NameOf(kModeNames, mode); }

FrontendMode FrontendOptions::Mode() const {
  if (const EnumName<FrontendMode>* m = FindName(kModeNames, mode)) return m->value;
  BBC_THROW() << "FrontendOptions: mode = '" << mode << "': must be one of " << NameList(kModeNames);
  return FrontendMode::kRgbd;  // not reached
}

std::string FrontendOptions::Validate() const {
  return Validator("")
      .Require(FindName(kModeNames, mode) != nullptr, "mode", "'" + mode + "'", "must be one of " + NameList(kModeNames))
      .InRange("min_inliers", min_inliers, 6, 100000)
      .InRange("max_init_frames", max_init_frames, 1, 100000)
      .InRange("ransac_px", ransac_px, 1e-3, 1e3)
      .InRange("keyframe_translation", keyframe_translation, 1e-6, 1e3)
      .InRange("keyframe_rotation_deg", keyframe_rotation_deg, 1e-6, 180.0)
      .InRange("keyframe_tracked_ratio", keyframe_tracked_ratio, 0.0, 1.0)
      .InRange("keyframe_max_gap", keyframe_max_gap, 1, 100000)
      .InRange("min_depth", min_depth, 1e-6, 1e3)
      .Require(depth_edge_ratio == 0 || (depth_edge_ratio >= 1 && depth_edge_ratio <= 100), "depth_edge_ratio", depth_edge_ratio,
               "must be 0 or in [1, 100]")
      .Require(max_depth > min_depth && max_depth <= 1e4, "max_depth", max_depth, "must be in (min_depth, 1e4]")
      .InRange("min_parallax_deg", min_parallax_deg, 0.0, 90.0)
      .Require(realign_px >= 0 && realign_px <= 100, "realign_px", realign_px, "must be in [0, 100] (0 = off)")
      .InRange("mono_init_parallax_deg", mono_init_parallax_deg, 0.0, 90.0)
      .InRange("mono_scene_depth", mono_scene_depth, 1e-3, 1e3)
      .InRange("local_ba_window", local_ba_window, 0, 64)
      .InRange("local_ba_iterations", local_ba_iterations, 1, 1000)
      .Section("tracker", tracker.Validate())
      .message();
}

using namespace frontend_internal;

void Odometry::Impl::CheckInputs(int64_t index, const cv::Mat& gray, const cv::Mat& depth, const std::optional<Pose>& gt) const {
  const auto size_text = [](const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); };
  const std::string camera_size = std::to_string(camera.width()) + "x" + std::to_string(camera.height());
  if (gray.empty()) BBC_THROW() << "frame " << index << ": image missing";
  if (gray.type() != CV_8UC1) {
    BBC_THROW() << "frame " << index << ": image is " << cv::typeToString(gray.type())
                << ", the front end needs 8-bit grey (CV_8UC1)";
  }
  if (gray.cols != camera.width() || gray.rows != camera.height()) {
    BBC_THROW() << "frame " << index << ": image is " << size_text(gray) << ", the camera " << camera_size;
  }
  if (Rgbd()) {
    if (depth.empty()) BBC_THROW() << "frame " << index << ": depth missing (rgbd mode needs a depth image)";
    if (depth.type() != CV_32FC1) {
      BBC_THROW() << "frame " << index << ": depth is " << cv::typeToString(depth.type())
                  << ", rgbd mode needs CV_32F metres";
    }
    if (depth.cols != camera.width() || depth.rows != camera.height()) {
      BBC_THROW() << "frame " << index << ": depth is " << size_text(depth) << ", the camera " << camera_size;
    }
  } else if (!Tracks() && !gt.has_value()) {
    BBC_THROW() << "frame " << index << ": ground-truth pose missing (gt-pose mode needs one)";
  }
}

// Drops the bookkeeping of tracks the tracker no longer has.
void Odometry::Impl::ForgetDeadTracks() {
  std::unordered_set<int64_t> live;
  for (const Track& t : tracker.tracks()) live.insert(t.id);
  for (auto it = point_of_track.begin(); it != point_of_track.end();) {
    it = live.count(it->first) ? std::next(it) : point_of_track.erase(it);
  }
  for (auto it = first_observation.begin(); it != first_observation.end();) {
    it = live.count(it->first) ? std::next(it) : first_observation.erase(it);
  }
}

int Odometry::Impl::TrackedPoints() const {
  int n = 0;
  for (const Track& t : tracker.tracks()) n += point_of_track.count(t.id) > 0;
  return n;
}

bool Odometry::Impl::IsKeyframe(int64_t index, const Pose& T_cam_world, int tracked) const {
  return tracked < options.keyframe_tracked_ratio * keyframe_tracked ||
         (Centre(T_cam_world) - Centre(keyframe_pose)).norm() >= options.keyframe_translation ||
         RotationDeg(T_cam_world, keyframe_pose) >= options.keyframe_rotation_deg ||
         index - keyframe_frame >= options.keyframe_max_gap;
}

void Odometry::Impl::AddMapKeyframe(int64_t index, const Pose& T_cam_world) {
  keyframes.push_back(index);
  keyframe_segments.push_back(segment);
  keyframe_poses[index] = T_cam_world;
}

// The keyframe work: observations of tracked points, new corners, new points, local BA.
void Odometry::Impl::MakeKeyframe(int64_t index, const Pose& T_cam_world, const cv::Mat& depth) {
  AddMapKeyframe(index, T_cam_world);
  for (const Track& t : tracker.tracks()) {
    const auto it = point_of_track.find(t.id);
    if (it != point_of_track.end()) points[it->second].observations.emplace_back(index, t.uv);
  }
  if (Rgbd()) {
    tracker.Detect();
    CreateDepthPoints(index, T_cam_world, depth);
  } else {
    TriangulatePoints(index, T_cam_world);
    tracker.Detect();
    for (const Track& t : tracker.tracks()) {
      if (!point_of_track.count(t.id) && !first_observation.count(t.id)) {
        first_observation[t.id] = FirstObservation{index, t.uv};
      }
    }
  }
  LocalBundleAdjust();
  BecomeLastKeyframe(index);
}

void Odometry::Impl::BecomeLastKeyframe(int64_t index) {
  keyframe_pose = keyframe_poses.at(index);
  keyframe_frame = index;
  keyframe_tracked = TrackedPoints();
  keyframe_pyramid = tracker.pyramid();
  keyframe_uv.clear();
  for (const Track& t : tracker.tracks()) keyframe_uv[t.id] = t.uv;
}

// Textureless start: none of the first max_init_frames frames of the sequence had
// min_inliers usable corners.
void Odometry::Impl::CheckInitFrames(int64_t index, int usable) {
  best_usable = std::max(best_usable, usable);
  if (usable >= options.min_inliers || segment > 0 || index - init_start + 1 < options.max_init_frames) return;
  std::ostringstream frames;
  frames << (index == init_start ? "frame " + std::to_string(index)
                                 : "frames " + std::to_string(init_start) + "-" + std::to_string(index));
  if (Rgbd() && best_usable == 0 && tracker.tracks().size() > 0) {
    BBC_THROW() << frames.str() << ": no corner has a usable sensor depth (" << tracker.tracks().size()
                << " corners tracked; are the depth images all zero, or every depth outside slam.frontend.min_depth = "
                << options.min_depth << " … max_depth = " << options.max_depth << " m?)";
  }
  BBC_THROW() << frames.str() << ": only " << best_usable << (Rgbd() ? " corners with depth" : " corners")
              << ", at least " << options.min_inliers
              << " needed (slam.frontend.min_inliers); is the sequence textureless, or do slam.frontend.tracker's settings "
              << "(max_features " << options.tracker.max_features << ", fast_threshold " << options.tracker.fast_threshold
              << ") let too few corners through?";
}

Odometry::Odometry(const FrontendOptions& options, const PinholeCamera& camera) {
  const std::string message = options.Validate();
  if (!message.empty()) BBC_THROW() << "FrontendOptions: " << message;
  if (camera.width() <= 0 || camera.height() <= 0) {
    BBC_THROW() << "front end: camera of size " << camera.width() << "x" << camera.height();
  }
  impl_ = std::make_unique<Impl>(options, camera);
}

Odometry::~Odometry() = default;

FrameResult Odometry::Process(const cv::Mat& gray, const cv::Mat& depth, const std::optional<Pose>& gt_T_cam_world,
                              double timestamp) {
  Impl& m = *impl_;
  const int64_t index = m.frames;
  m.CheckInputs(index, gray, depth, gt_T_cam_world);
  FrameResult result;
  result.index = index;
  result.timestamp = timestamp;
  result.tracks = m.tracker.Track(gray);
  m.ForgetDeadTracks();
  if (m.initialized && m.options.realign_px > 0) m.tracker.Realign(m.keyframe_pyramid, m.keyframe_uv, m.options.realign_px);

  if (!m.initialized && m.Mono()) {
    if (!m.InitializeMono(index)) {
      ++m.frames;
      result.initialized = false;  // result.tracks: the tracks it had (why it did not start)
      return result;
    }
    m.initialized = true;
    m.recent.clear();
    result.T_cam_world = m.keyframe_poses.at(index);
    result.keyframe = true;
    result.tracks = static_cast<int>(m.tracker.tracks().size());
    result.inliers = m.TrackedPoints();
  } else if (!m.initialized) {
    const Pose T_cam_world = m.Rgbd() ? Pose::Identity() : *gt_T_cam_world;
    m.MakeKeyframe(index, T_cam_world, depth);
    const int usable = m.Rgbd() ? m.TrackedPoints() : static_cast<int>(m.tracker.tracks().size());
    m.CheckInitFrames(index, usable);
    if (usable < m.options.min_inliers) {
      // Not enough to start on: forget this frame and try the next one.
      m.points.clear();
      m.keyframes.clear();
      m.keyframe_segments.clear();
      m.keyframe_poses.clear();
      m.point_of_track.clear();
      m.first_observation.clear();
      m.tracker.Clear();
      ++m.frames;
      result.initialized = false;  // result.tracks: the tracks it had (why it did not start)
      return result;
    }
    m.initialized = true;
    result.T_cam_world = T_cam_world;
    result.keyframe = true;
    result.tracks = static_cast<int>(m.tracker.tracks().size());
    result.inliers = m.TrackedPoints();
  } else {
    const Pose prediction = m.Predict();
    Pose T_cam_world = m.Tracks() ? prediction : *gt_T_cam_world;
    bool lost = result.tracks < m.options.min_inliers;
    if (m.Tracks() && !lost) lost = !m.SolvePose(prediction, &T_cam_world, &result.inliers);
    if (!m.Tracks()) result.inliers = m.DropOutlierTracks(T_cam_world);
    if (lost && m.Rgbd() && m.options.dense_fallback && m.DenseAlign(gray, depth, prediction, &T_cam_world)) {
      // The tracks are gone but the pose is known: a keyframe with new map points here,
      // in the same metric map (no new segment).
      ++m.dense_tracked;
      m.tracker.Clear();
      m.point_of_track.clear();
      result.dense = true;
      result.keyframe = true;
    } else if (lost) {
      // rgbd and mono keep the prediction; a new segment starts at this frame.
      if (m.Tracks()) T_cam_world = prediction;
      ++m.lost;
      ++m.segment;
      m.tracker.Clear();
      m.point_of_track.clear();
      m.first_observation.clear();
      result.lost = true;
      if (m.Mono()) {
        // A new two-view initialization, its reference this frame at the predicted pose.
        m.initialized = false;
        m.init_start = index;
        m.StartReference(index, T_cam_world);
      } else {
        result.keyframe = true;
      }
    } else {
      result.keyframe = m.IsKeyframe(index, T_cam_world, result.inliers);
    }
    if (result.keyframe) {
      m.MakeKeyframe(index, T_cam_world, depth);
      T_cam_world = m.keyframe_poses.at(index);
    }
    result.T_cam_world = T_cam_world;
  }
  if (result.initialized) m.RememberFrame(gray, depth, result.T_cam_world);
  m.recent.push_back(result.T_cam_world);
  if (m.recent.size() > 2) m.recent.erase(m.recent.begin());
  ++m.frames;
  return result;
}

const std::vector<FrontendPoint>& Odometry::points() const { return impl_->points; }
const std::vector<int64_t>& Odometry::keyframes() const { return impl_->keyframes; }
int Odometry::lost_count() const { return impl_->lost; }
int Odometry::dense_tracked_count() const { return impl_->dense_tracked; }
int Odometry::segments() const { return impl_->segment + 1; }
const FrontendOptions& Odometry::options() const { return impl_->options; }

Pose Odometry::KeyframePose(int64_t frame) const {
  const auto it = impl_->keyframe_poses.find(frame);
  if (it == impl_->keyframe_poses.end()) BBC_THROW() << "front end: frame " << frame << " is not a keyframe";
  return it->second;
}

}  // namespace bbc
