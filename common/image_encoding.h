#pragma once

// Pixels as ROS's sensor_msgs/Image encodings name them, to this project's conventions
// (data/frame.h): images 8-bit BGR or grey, depth CV_32F metres with 0 = missing. Shared by
// the bag reader (data/rosbag.h) and the ROS node (ros/bbc_ros.cc); no ROS type here.

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace bbc {

// A message's pixel block: `height` rows of `step` bytes in `bytes` bytes at `data`.
struct EncodedPixels {
  std::string encoding;
  int width = 0, height = 0;
  size_t step = 0;
  const uint8_t* data = nullptr;
  size_t bytes = 0;
  bool big_endian = false;
};

// Throw bbc::Error naming `source` unless ImageFromEncoding / DepthFromEncoding read `encoding`
// (for a check before any pixel is read, e.g. a bag's index).
void CheckImageEncoding(const std::string& encoding, const std::string& source);
void CheckDepthEncoding(const std::string& encoding, const std::string& source);

// rgb8 (reordered to BGR), bgr8, mono8; a copy. Throws bbc::Error naming `source` for another
// encoding or a block too short for its size.
cv::Mat ImageFromEncoding(const EncodedPixels& pixels, const std::string& source);
// 32FC1 metres (NaN, infinities and values <= 0 become 0: TUM's bags mark no depth with NaN)
// or 16UC1 millimetres; a copy. Throws as above.
cv::Mat DepthFromEncoding(const EncodedPixels& pixels, const std::string& source);

}  // namespace bbc
