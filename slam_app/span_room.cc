#include "slam_app/span_room.h"

#include <cmath>

#include "common/check.h"
#include "common/depth_metrics.h"

namespace bbc {

SpanRoom::SpanRoom(const PinholeCamera& camera, int neighbours, int stride)
    : camera_(camera), neighbours_(neighbours), stride_(stride) {
  BBC_CHECK(neighbours >= 0 && stride >= 1) << "SpanRoom: neighbours " << neighbours << ", stride " << stride;
}

void SpanRoom::Add(const cv::Mat& fit, const cv::Mat& best, const cv::Mat& gt, const std::optional<Pose>& T_cam_world_gt) {
  BBC_CHECK(fit.type() == CV_32FC1 && best.type() == CV_32FC1 && gt.type() == CV_32FC1) << "SpanRoom: CV_32F depths";
  BBC_CHECK(fit.size() == gt.size() && best.size() == gt.size() && gt.cols == camera_.width() && gt.rows == camera_.height())
      << "SpanRoom: depth " << gt.cols << "x" << gt.rows << " for a " << camera_.width() << "x" << camera_.height() << " camera";
  ++keyframes_;
  View view;
  view.in_span = cv::Mat::zeros(gt.size(), CV_32FC1);
  view.gt = gt;
  for (int y = 0; y < gt.rows; ++y) {
    for (int x = 0; x < gt.cols; ++x) {
      const float g = gt.at<float>(y, x);
      if (!(g > kMinValidDepth)) continue;
      const double in = fit.at<float>(y, x) - best.at<float>(y, x), out = best.at<float>(y, x) - g;
      view.in_span.at<float>(y, x) = static_cast<float>(in);
      in_sq_ += in * in;
      out_sq_ += out * out;
      fit_sq_ += (in + out) * (in + out);
      ++pixels_;
    }
  }
  if (!T_cam_world_gt) {
    recent_.clear();
    return;
  }
  view.T_cam_world = *T_cam_world_gt;
  for (const View& earlier : recent_) Compare(view, earlier);
  recent_.push_front(std::move(view));
  while (static_cast<int>(recent_.size()) > neighbours_) recent_.pop_back();
}

void SpanRoom::Compare(const View& current, const View& earlier) {
  const Pose T_e_c = earlier.T_cam_world * current.T_cam_world.Inverse();
  int64_t seen = 0, sampled = 0;
  for (int y = 0; y < current.gt.rows; y += stride_) {
    for (int x = 0; x < current.gt.cols; x += stride_) {
      const float g = current.gt.at<float>(y, x);
      if (!(g > kMinValidDepth)) continue;
      ++sampled;
      const Eigen::Vector3d X = T_e_c * camera_.Unproject(Eigen::Vector2d(x, y), g);
      if (X.z() <= kMinValidDepth) continue;
      const Eigen::Vector2d uv = camera_.Project(X);
      const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
      if (u < 0 || v < 0 || u >= earlier.gt.cols || v >= earlier.gt.rows) continue;
      const float ge = earlier.gt.at<float>(v, u);
      if (!(ge > kMinValidDepth) || std::abs(ge - X.z()) > 0.02 * X.z()) continue;
      const double a = current.in_span.at<float>(y, x), b = earlier.in_span.at<float>(v, u);
      shared_sq_ += 0.25 * (a + b) * (a + b);
      disagree_sq_ += 0.25 * (a - b) * (a - b);
      ++seen;
    }
  }
  if (sampled == 0) return;
  ++pairs_;
  covisible_ += seen;
  sampled_ += sampled;
}

SpanRoomSummary SpanRoom::Summary() const {
  SpanRoomSummary s;
  s.keyframes = keyframes_;
  if (pixels_ > 0) {
    s.fit_rms = std::sqrt(fit_sq_ / pixels_);
    s.in_span_rms = std::sqrt(in_sq_ / pixels_);
    s.out_of_span_rms = std::sqrt(out_sq_ / pixels_);
  }
  s.pairs = pairs_;
  s.covisible_points = covisible_;
  s.shared_share = shared_sq_ + disagree_sq_ > 0 ? shared_sq_ / (shared_sq_ + disagree_sq_) : NAN;
  s.covisible_share = sampled_ > 0 ? static_cast<double>(covisible_) / sampled_ : NAN;
  return s;
}

}  // namespace bbc
