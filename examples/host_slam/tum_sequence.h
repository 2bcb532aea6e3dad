#pragma once

// The host's own reader of a TUM RGB-D sequence folder (rgb.txt, depth.txt, groundtruth.txt,
// PNG images through libpng): a host SLAM brings its own input; the plug-in reads no files.
// Intrinsics and lens distortion are the Freiburg camera the folder's name gives (fr1 and fr2
// images are distorted: the mapper undistorts them, plugin/host_camera.h).

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <plugin/host_camera.h>

namespace host {

struct Frame {
  double timestamp = 0;
  cv::Mat image;  // BGR, 8-bit
  cv::Mat depth;  // CV_32F metres, 0 = none
  // T_cam_world from the ground truth nearest in time (within 20 ms), if any.
  std::optional<bbc::Pose> T_cam_world;
};

class TumSequence {
 public:
  // Throws std::runtime_error naming the file on a missing list, a malformed line or a folder
  // whose name names no Freiburg camera.
  explicit TumSequence(const std::string& folder);
  size_t size() const { return rgb_.size(); }
  // Reads frame i (its colour image, the depth image nearest in time); throws naming the file.
  Frame Get(size_t i) const;
  // The camera (intrinsics scaled to the images' size, distortion) as the mapper takes it.
  const bbc::HostCamera& camera() const { return camera_; }

 private:
  struct Entry {
    double time;
    std::string file;
  };
  std::string folder_;
  std::vector<Entry> rgb_, depth_;
  std::vector<std::pair<double, bbc::Pose>> truth_;  // time, T_world_cam
  bbc::HostCamera camera_;
};

// 8-bit grey / RGB / RGBA or 16-bit grey PNG → CV_8UC3 (BGR) or CV_16U; throws naming the file.
cv::Mat ReadPng(const std::string& path);
// CV_16U grey PNG; throws naming the file.
void WritePng16(const std::string& path, const cv::Mat& image);

}  // namespace host
