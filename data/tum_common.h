#pragma once

// Internal to bbc_data (not installed): what the TUM folder reader and the bag reader share,
// so that a bag and the folder made from it give the same frames.

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "data/frame.h"

namespace bbc {

// TUM's depth PNGs: value = metres × 5000.
inline constexpr double kTumDepthScale = 5000.0;

// rgb.txt / depth.txt entries: "timestamp path" lines, '#' comments.
struct TumListEntry {
  double time = 0.0;
  // The timestamp as written (the frame id).
  std::string stamp;
  std::string file;
};
// Throws bbc::Error naming the file and line on a malformed line.
std::vector<TumListEntry> ReadTumList(const std::string& path);

// The Freiburg camera named by a sequence folder (rgbd_dataset_freiburgN_…; 640×480) with
// its published distortion (k1 k2 p1 p2 k3; fr3 images are already undistorted), nullopt
// when the name has none.
struct FreiburgCamera {
  PinholeCamera camera;
  std::vector<double> distortion;
};
std::optional<FreiburgCamera> FreiburgCameraOf(const std::string& folder);

// TUM's associate.py: all (a, b) pairs whose times differ by at most `tolerance` seconds,
// matched greedily by time difference, one-to-one. Returns (a, b) index pairs in a's order.
std::vector<std::pair<size_t, size_t>> AssociateByTime(const std::vector<double>& a, const std::vector<double>& b,
                                                       double tolerance);

// Undoes the lens distortion (OpenCV's k1 k2 p1 p2 k3) of a frame whose camera is already
// set: the image bilinearly, the registered depth by nearest neighbour (no mixing across
// edges), both to the same pinhole camera. Nothing when `distortion` is empty or all zero.
void UndistortRegistered(Frame& frame, const std::vector<double>& distortion);

}  // namespace bbc
