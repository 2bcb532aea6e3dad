#pragma once

// ROS 1 bags as the benchmarks publish them (docs/formats.md, "rosbag"): read with the
// rosbag storage library (no ROS master), compressed chunks (bz2, lz4) included. Defaults are
// TUM RGB-D's bags: colour /camera/rgb/image_color (rgb8), depth /camera/depth/image (32FC1
// metres, NaN = none), the camera from /camera/rgb/camera_info (plumb_bob distortion
// undone as the TUM folder reader does), ground truth from /tf as /world -> /kinect. Other
// bags (EuRoC: /cam0/image_raw mono8, no depth, the camera from data.intrinsics) are the
// data.bag.* keys. Colour and depth are associated by their header stamps with
// data.association_tolerance, as TUM's associate.py does for the folders; ground truth is
// interpolated with data.pose_tolerance. Frame ids are the colour stamps written as the TUM
// folders write them (seconds with 6 decimals), so a bag and the folder made from it give the
// same frames.
//
// Opening reads the bag's index and every message header once (stamps and encodings; a bag
// is never held in memory); Get() reads one colour and one depth message.

#include <memory>
#include <string>

#include "common/progress.h"
#include "data/dataset.h"

namespace bbc {

// Whether this build reads bags (the ROS packages were found at configure time).
bool RosbagSupported();

// `options.path`: a .bag file; options.bag names the topics and frames.
std::unique_ptr<Dataset> OpenRosbag(const DatasetOptions& options);

// Writes a TUM RGB-D sequence folder (rgb.txt, depth.txt, groundtruth.txt, images) as a bag
// laid out as TUM publishes theirs (the topics above, each image at its own stamp, /tf at the
// ground truth's stamps, camera_info with every colour image): the converse of TUM's own
// bag-to-folder tools, for tests and for users with folders. `compression`: none, bz2 or
// lz4. Writes `bag_path` atomically.
void WriteTumBag(const std::string& tum_folder, const std::string& bag_path, const std::string& compression);

}  // namespace bbc

namespace bbc::synth {
struct SynthOptions;
// bbc synth --format rosbag: the TUM sequences of the world, each as <name>.bag (lz4) with its
// ground-truth surface <name>.mesh.ply beside it.
void WriteRosbag(const SynthOptions& options, const std::string& folder, ProgressBar& progress);
}  // namespace bbc::synth
