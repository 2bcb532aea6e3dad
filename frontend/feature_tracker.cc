#include "frontend/feature_tracker.h"

#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <unordered_set>

#include "common/check.h"

namespace bbc {

void TrackerOptions::Visit(OptionsVisitor& v) {
  v.Field("max_features", max_features);
  v.Field("min_distance", min_distance);
  v.Field("fast_threshold", fast_threshold);
  v.Field("klt_window", klt_window);
  v.Field("klt_levels", klt_levels);
  v.Field("max_forward_backward_px", max_forward_backward_px);
  v.Field("border", border);
}

std::string TrackerOptions::Validate() const {
  return Validator("")
      .InRange("max_features", max_features, 1, 100000)
      .InRange("min_distance", min_distance, 0.0, 1e4)
      .InRange("fast_threshold", fast_threshold, 1, 255)
      .Require(klt_window >= 3 && klt_window <= 101 && klt_window % 2 == 1, "klt_window", klt_window, "must be odd and in [3, 101]")
      .InRange("klt_levels", klt_levels, 0, 8)
      .InRange("max_forward_backward_px", max_forward_backward_px, 1e-3, 1e3)
      .InRange("border", border, 0, 4096)
      .message();
}

FeatureTracker::FeatureTracker(const TrackerOptions& options) : options_(options) {
  const std::string message = options_.Validate();
  if (!message.empty()) BBC_THROW() << "TrackerOptions: " << message;
}

namespace {

// Accepted positions on a grid of min_distance cells, for exact distance queries.
class SpacingGrid {
 public:
  SpacingGrid(int width, int height, double min_distance)
      : min_distance_(min_distance), cell_(std::max(min_distance, 1.0)),
        cols_(static_cast<int>(width / cell_) + 1), rows_(static_cast<int>(height / cell_) + 1),
        cells_(static_cast<size_t>(cols_) * rows_) {}

  // Whether `p` lies at least min_distance from every added position.
  bool Free(const cv::Point2f& p) const {
    const int cx = Cell(p.x, cols_), cy = Cell(p.y, rows_);
    for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, rows_ - 1); ++y) {
      for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, cols_ - 1); ++x) {
        for (const cv::Point2f& q : cells_[static_cast<size_t>(y) * cols_ + x]) {
          const double dx = p.x - q.x, dy = p.y - q.y;
          if (dx * dx + dy * dy < min_distance_ * min_distance_) return false;
        }
      }
    }
    return true;
  }
  void Add(const cv::Point2f& p) {
    cells_[static_cast<size_t>(Cell(p.y, rows_)) * cols_ + Cell(p.x, cols_)].push_back(p);
  }

 private:
  int Cell(float value, int count) const {
    return std::clamp(static_cast<int>(std::floor(value / cell_)), 0, count - 1);
  }
  double min_distance_, cell_;
  int cols_, rows_;
  std::vector<std::vector<cv::Point2f>> cells_;
};

}  // namespace

int FeatureTracker::Track(const cv::Mat& gray) {
  if (gray.empty()) BBC_THROW() << "feature tracker: empty image";
  if (gray.type() != CV_8UC1) {
    BBC_THROW() << "feature tracker: image type " << cv::typeToString(gray.type()) << ", CV_8UC1 needed";
  }
  if (!previous_.empty() && gray.size() != previous_.size()) {
    BBC_THROW() << "feature tracker: image is " << gray.cols << "x" << gray.rows << ", the first was "
                << previous_.cols << "x" << previous_.rows;
  }
  const cv::Size window(options_.klt_window, options_.klt_window);
  // Our own copy: pyramid level 0 may share the image's pixels.
  cv::Mat current = gray.clone();
  std::vector<cv::Mat> pyramid;
  const int levels = cv::buildOpticalFlowPyramid(current, pyramid, window, options_.klt_levels);
  if (previous_.empty() || tracks_.empty()) {
    previous_ = std::move(current);
    previous_pyramid_ = std::move(pyramid);
    return static_cast<int>(tracks_.size());
  }
  // With derivatives the pyramid holds (image, derivative) pairs per level.
  const int max_level = std::max(0, std::min(levels, static_cast<int>(previous_pyramid_.size()) / 2 - 1));
  std::vector<cv::Point2f> start, forward, backward;
  start.reserve(tracks_.size());
  for (const bbc::Track& t : tracks_) start.emplace_back(static_cast<float>(t.uv.x()), static_cast<float>(t.uv.y()));
  std::vector<uchar> status_forward, status_backward;
  std::vector<float> error;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  cv::calcOpticalFlowPyrLK(previous_pyramid_, pyramid, start, forward, status_forward, error, window,
                           max_level, criteria);
  backward = start;
  cv::calcOpticalFlowPyrLK(pyramid, previous_pyramid_, forward, backward, status_backward, error, window,
                           max_level, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
  const double lo = options_.border;
  const double hi_u = gray.cols - 1 - options_.border, hi_v = gray.rows - 1 - options_.border;
  std::vector<bbc::Track> kept;
  kept.reserve(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (!status_forward[i] || !status_backward[i]) continue;
    const cv::Point2f d = backward[i] - start[i];
    if (std::hypot(d.x, d.y) > options_.max_forward_backward_px) continue;
    const double u = forward[i].x, v = forward[i].y;
    if (!(u >= lo && u <= hi_u && v >= lo && v <= hi_v)) continue;
    bbc::Track t = tracks_[i];
    t.uv = Eigen::Vector2d(u, v);
    ++t.age;
    kept.push_back(t);
  }
  tracks_ = std::move(kept);
  previous_ = std::move(current);
  previous_pyramid_ = std::move(pyramid);
  return static_cast<int>(tracks_.size());
}

int FeatureTracker::Detect() {
  if (previous_.empty()) return 0;
  const int need = options_.max_features - static_cast<int>(tracks_.size());
  if (need <= 0) return 0;
  const double lo = options_.border;
  const double hi_u = previous_.cols - 1 - options_.border, hi_v = previous_.rows - 1 - options_.border;
  std::vector<cv::KeyPoint> corners;
  for (int threshold = options_.fast_threshold;; threshold = std::max(5, threshold / 2)) {
    corners.clear();
    cv::FAST(previous_, corners, threshold, /*nonmaxSuppression=*/true);
    corners.erase(std::remove_if(corners.begin(), corners.end(),
                                 [&](const cv::KeyPoint& k) {
                                   return !(k.pt.x >= lo && k.pt.x <= hi_u && k.pt.y >= lo && k.pt.y <= hi_v);
                                 }),
                  corners.end());
    if (static_cast<int>(corners.size()) >= options_.max_features / 4 || threshold <= 5) break;
  }
  std::stable_sort(corners.begin(), corners.end(),
                   [](const cv::KeyPoint& a, const cv::KeyPoint& c) { return a.response > c.response; });
  SpacingGrid grid(previous_.cols, previous_.rows, options_.min_distance);
  for (const bbc::Track& t : tracks_) grid.Add(cv::Point2f(static_cast<float>(t.uv.x()), static_cast<float>(t.uv.y())));
  int added = 0;
  for (const cv::KeyPoint& k : corners) {
    if (added >= need) break;
    const cv::Point2f p = k.pt;
    if (!grid.Free(p)) continue;
    grid.Add(p);
    bbc::Track t;
    t.id = next_id_++;
    t.uv = Eigen::Vector2d(p.x, p.y);
    t.age = 1;
    tracks_.push_back(t);
    ++added;
  }
  return added;
}

int FeatureTracker::Realign(const std::vector<cv::Mat>& reference_pyramid,
                            const std::unordered_map<int64_t, Eigen::Vector2d>& reference_uv, double max_shift_px) {
  if (reference_pyramid.empty() || previous_pyramid_.empty()) return 0;
  std::vector<size_t> which;
  std::vector<cv::Point2f> from, to;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const auto it = reference_uv.find(tracks_[i].id);
    if (it == reference_uv.end()) continue;
    which.push_back(i);
    from.emplace_back(static_cast<float>(it->second.x()), static_cast<float>(it->second.y()));
    to.emplace_back(static_cast<float>(tracks_[i].uv.x()), static_cast<float>(tracks_[i].uv.y()));
  }
  if (which.empty()) return 0;
  const cv::Size window(options_.klt_window, options_.klt_window);
  const int max_level = std::max(0, std::min(static_cast<int>(reference_pyramid.size()),
                                             static_cast<int>(previous_pyramid_.size())) / 2 - 1);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  std::vector<cv::Point2f> forward = to, backward = from;
  std::vector<uchar> status_forward, status_backward;
  std::vector<float> error;
  cv::calcOpticalFlowPyrLK(reference_pyramid, previous_pyramid_, from, forward, status_forward, error, window,
                           max_level, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
  cv::calcOpticalFlowPyrLK(previous_pyramid_, reference_pyramid, forward, backward, status_backward, error, window,
                           max_level, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
  const double lo = options_.border;
  const double hi_u = previous_.cols - 1 - options_.border, hi_v = previous_.rows - 1 - options_.border;
  int moved = 0;
  for (size_t k = 0; k < which.size(); ++k) {
    if (!status_forward[k] || !status_backward[k]) continue;
    const cv::Point2f back = backward[k] - from[k], shift = forward[k] - to[k];
    if (std::hypot(back.x, back.y) > options_.max_forward_backward_px || std::hypot(shift.x, shift.y) > max_shift_px) continue;
    if (!(forward[k].x >= lo && forward[k].x <= hi_u && forward[k].y >= lo && forward[k].y <= hi_v)) continue;
    tracks_[which[k]].uv = Eigen::Vector2d(forward[k].x, forward[k].y);
    ++moved;
  }
  return moved;
}

void FeatureTracker::Remove(const std::vector<int64_t>& ids) {
  if (ids.empty()) return;
  const std::unordered_set<int64_t> drop(ids.begin(), ids.end());
  tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(),
                               [&drop](const bbc::Track& t) { return drop.count(t.id) > 0; }),
                tracks_.end());
}

void FeatureTracker::Clear() { tracks_.clear(); }

}  // namespace bbc
