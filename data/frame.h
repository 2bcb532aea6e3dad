#pragma once

// One frame of any dataset: what every reader returns.

#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "common/camera.h"
#include "common/network_input.h"  // ToGray, for the readers' users
#include "common/pose.h"

namespace bbc {

struct Frame {
  // As stored: CV_8UC3 (BGR channel order, OpenCV's) or CV_8UC1.
  cv::Mat image;
  // CV_32F metres along the optical axis, 0 = missing; empty when the dataset has no depth
  // (EuRoC).
  cv::Mat depth;
  // Intrinsics of `image` (and of `depth`, which is registered to it).
  PinholeCamera camera;
  // Ground-truth pose when the dataset has one for this frame.
  std::optional<Pose> T_cam_world;
  // Seconds (the dataset's own clock).
  double timestamp = 0.0;
  // Unique within the dataset, e.g. "train/kitchen_0001/00012" or "scene0000_00/417".
  std::string id;
};

// Checks a frame's invariants (sizes agree, depth is CV_32F, finite, non-negative); throws
// bbc::Error naming `source` and the first violation. Readers call it on what they return.
void ValidateFrame(const Frame& frame, const std::string& source);

}  // namespace bbc
