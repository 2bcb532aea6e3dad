#include "data/inspect.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "common/file_util.h"
#include "imageio/image_io.h"

namespace bbc {

Json ShowFrame(const Dataset& dataset, size_t index, const SparseOptions& sparse, uint64_t seed,
               const std::string& out_dir, bool overwrite) {
  if (index >= dataset.size()) {
    BBC_THROW() << "--index " << index << ": the dataset has " << dataset.size() << " frames";
  }
  const Frame frame = dataset.Get(index);
  // Written whole or not at all; an existing folder only with overwrite.
  StagingDir staging(out_dir, overwrite);
  const std::string out = staging.path();
  WriteImage(out + "/image.png", frame.image);
  Json j;
  j["id"] = frame.id;
  j["width"] = frame.image.cols;
  j["height"] = frame.image.rows;
  j["channels"] = frame.image.channels();
  j["intrinsics"] = {frame.camera.fx(), frame.camera.fy(), frame.camera.cx(), frame.camera.cy()};
  j["timestamp"] = frame.timestamp;
  if (frame.T_cam_world) {
    const Eigen::Matrix4d m = frame.T_cam_world->ToMatrix();
    Json rows = Json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    j["T_cam_world"] = rows;
  } else {
    j["T_cam_world"] = nullptr;
  }
  cv::Mat drawn = frame.image.channels() == 3 ? frame.image.clone() : cv::Mat();
  if (drawn.empty()) cv::cvtColor(frame.image, drawn, cv::COLOR_GRAY2BGR);
  if (frame.depth.empty()) {
    j["points"] = 0;
  } else {
    WriteDepthPng(out + "/depth_mm.png", frame.depth, 1000.0);
    WriteImage(out + "/depth_color.png", ColorizeDepth(frame.depth));
    j["protocol"] = sparse.protocol;
    try {
      const SparseSample sample = SampleSparse(ToGray(frame.image), frame.depth, sparse, seed, nullptr,
                                               dataset.kind() + " frame " + frame.id);
      for (size_t i = 0; i < sample.input.size(); ++i) {
        const cv::Point p(static_cast<int>(std::lround(sample.input.uv[i].x())),
                          static_cast<int>(std::lround(sample.input.uv[i].y())));
        cv::circle(drawn, p, 3, sample.input.perturbed[i] ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 255, 0), 1);
      }
      j["points"] = sample.input.size();
    } catch (const Error& e) {
      // The frame is still shown; the JSON line says why it has no points.
      j["points"] = 0;
      j["sparse_error"] = e.what();
    }
  }
  WriteImage(out + "/sparse.png", drawn);
  staging.Commit();
  return j;
}

Json DatasetStats(const Dataset& dataset, int stride, ProgressBar* progress) {
  BBC_CHECK_GT(stride, 0);
  double min_depth = std::numeric_limits<double>::infinity(), max_depth = 0, valid = 0, pixels = 0;
  int frames = 0, with_pose = 0;
  Json sizes = Json::object();
  for (size_t i = 0; i < dataset.size(); i += stride) {
    const Frame frame = dataset.Get(i);
    ++frames;
    with_pose += frame.T_cam_world.has_value();
    sizes[std::to_string(frame.image.cols) + "x" + std::to_string(frame.image.rows)] =
        sizes.value(std::to_string(frame.image.cols) + "x" + std::to_string(frame.image.rows), 0) + 1;
    if (!frame.depth.empty()) {
      cv::Mat mask = frame.depth > 0;
      const int n = cv::countNonZero(mask);
      if (n > 0) {
        double lo, hi;
        cv::minMaxLoc(frame.depth, nullptr, &hi);
        cv::minMaxLoc(frame.depth, &lo, nullptr, nullptr, nullptr, mask);
        min_depth = std::min(min_depth, lo);
        max_depth = std::max(max_depth, hi);
      }
      valid += n;
      pixels += static_cast<double>(frame.depth.total());
    }
    if (progress != nullptr) progress->Advance();
  }
  Json j;
  j["kind"] = dataset.kind();
  j["frames"] = dataset.size();
  j["inspected"] = frames;
  j["skipped"] = dataset.skipped();
  j["with_pose"] = with_pose;
  j["sizes"] = sizes;
  j["depth_min_m"] = std::isfinite(min_depth) ? Json(min_depth) : Json(nullptr);
  j["depth_max_m"] = pixels > 0 ? Json(max_depth) : Json(nullptr);
  j["valid_ratio"] = pixels > 0 ? Json(valid / pixels) : Json(nullptr);
  j["identity"] = dataset.Identity();
  return j;
}

}  // namespace bbc
