#pragma once

// The dataset readers behind one interface (docs/formats.md):
//
//   kind            path                                   frames
//   native          folder written by `bbc synth`          every frame of every scene
//   nyu-mat         nyu_depth_v2_labeled.mat               the split's images (splits.mat)
//   nyu-h5          sparse-to-dense tree (train/, val/)    the split's files
//   scannet-sens    sceneXXXX_XX.sens (or its folder), or  frames with valid poses
//                   a scans/ root of such folders
//   scannet-frames  exported folder (color/ depth/ pose/ intrinsic/), or a root of them
//   tum             TUM RGB-D sequence folder              associated rgb/depth pairs
//   euroc           EuRoC ASL sequence folder (mav0/)      cam0 images, undistorted
//   rosbag          a ROS 1 bag (.bag; TUM's by default)   colour images with depth by stamp
//   synth-stream    (none: the config's synth section)     rooms of the synthetic world rendered
//                                                          on demand (data/synth_stream.h)
//
// Readers are random access (training) and iterate in order (sequences). Get() is
// thread-safe. Bad files give one bbc::Error line naming the file.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/options.h"
#include "data/frame.h"

namespace bbc {

// rosbag: where the frames are in a bag (data/rosbag.h; defaults: TUM RGB-D's bags).
struct BagTopics {
  // sensor_msgs/Image, rgb8 / bgr8 / mono8.
  std::string image_topic = "/camera/rgb/image_color";
  // sensor_msgs/Image, 32FC1 metres (NaN = no depth) or 16UC1 millimetres; "" = no depth.
  std::string depth_topic = "/camera/depth/image";
  // sensor_msgs/CameraInfo of the colour camera; "" = data.intrinsics.
  std::string camera_info_topic = "/camera/rgb/camera_info";
  // Ground truth: tf2_msgs/TFMessage transforms world_frame -> camera_frame on tf_topic, or
  // geometry_msgs/PoseStamped / TransformStamped on pose_topic when that is set; "" = none.
  std::string tf_topic = "/tf";
  std::string world_frame = "/world";
  std::string camera_frame = "/kinect";
  std::string pose_topic;

  void Visit(OptionsVisitor& v);
};

struct DatasetOptions {
  // One of the kinds above.
  std::string kind = "native";
  // The dataset's file or folder.
  std::string path;
  // Which frames: "all", "train" or "test" (nyu-mat: splits.mat; nyu-h5: train/ or
  // val/official/; others: the whole sequence for "all", and every `test_every`-th frame
  // for "test", the rest for "train").
  std::string split = "all";
  // nyu-mat: the split file, splits.mat (MATLAB v5, 1-based trainNdxs/testNdxs) or a text
  // file of 1-based indices; empty = "splits.mat" next to the .mat file. ScanNet with a
  // scans/ root: a list of scan ids, one per line (the official scannetv2_train.txt /
  // scannetv2_val.txt); empty = every scan in the root.
  std::string split_file;
  // For kinds without a native split: every test_every-th frame is a test frame.
  int test_every = 10;
  // NYUv2 evaluation protocol: resize to 240×320 and centre-crop 228×304 (intrinsics adjusted).
  bool eval_crop = false;
  // TUM: rgb/depth association tolerance, seconds.
  double association_tolerance = 0.02;
  // TUM: ground-truth interpolation/nearest tolerance, seconds.
  double pose_tolerance = 0.02;
  // Intrinsics [fx, fy, cx, cy] (pixels) overriding the dataset's; empty = the dataset's
  // (TUM has none in its files; the default there is the Freiburg camera named by the folder).
  std::vector<double> intrinsics;
  // TUM: depth PNG units per metre (0 = the format's 5000; e.g. 1000 for a sensor that writes
  // millimetres in the TUM layout). The other formats carry theirs and take 0 only.
  double depth_scale = 0;
  // rosbag only.
  BagTopics bag;

  void Visit(OptionsVisitor& v);
  std::string Validate() const;
};

class Dataset {
 public:
  virtual ~Dataset() = default;
  virtual size_t size() const = 0;
  // Frame `index` (< size()); throws bbc::Error naming the file on a bad frame.
  virtual Frame Get(size_t index) const = 0;
  // The id Get(index) will carry, without reading the frame.
  virtual std::string FrameId(size_t index) const = 0;
  virtual std::string kind() const = 0;
  // Frames the reader dropped (ScanNet: invalid poses; TUM: unassociated images).
  virtual size_t skipped() const { return 0; }
  // A stream renders its frames on demand and has no end (synth-stream's training split):
  // size() is then a bound on the index, not a count to iterate, and the trainer walks it in
  // order instead of permuting it.
  virtual bool streamed() const { return false; }
  // Identifies the frames (kind, frame-shaping options, count, every frame id, and the
  // content of the first and last frames): a FAST cache made for another dataset or another
  // crop has another identity. Reads two frames.
  std::string Identity() const;

 protected:
  // Options that change what Get() returns (e.g. the eval crop); part of Identity().
  virtual std::string ShapeKey() const { return ""; }
};

namespace synth {
struct SynthOptions;
}

// The ground-truth surface of a sequence for the mesh metrics: folder/mesh.ply for a folder,
// X.mesh.ply beside a file X.bag (data/rosbag.h); "" when there is none.
std::string GroundTruthMeshOf(const std::string& sequence);

// Opens the dataset of options.kind, one of the formats of data/formats.h. `world` is the
// synthetic world that kind synth-stream renders (the project config's synth section); the
// other kinds ignore it.
std::unique_ptr<Dataset> OpenDataset(const DatasetOptions& options, const synth::SynthOptions* world = nullptr);

}  // namespace bbc

namespace bbc {

// Several datasets as one (frames in the order of the parts; kind and id of each part's own).
std::unique_ptr<Dataset> ConcatDatasets(std::vector<std::unique_ptr<Dataset>> parts);

// For kinds without a split of their own: the indices of `count` frames in options.split
// ("all": every frame; "test": every test_every-th; "train": the others).
std::vector<size_t> SelectSplit(size_t count, const DatasetOptions& options);

// The camera options.intrinsics ([fx, fy, cx, cy]) gives an image of width × height; nullopt
// when empty. Throws bbc::Error naming data.intrinsics when malformed.
std::optional<PinholeCamera> IntrinsicsOverride(const DatasetOptions& options, int width, int height);
// options.intrinsics as it enters a dataset's identity: "" when empty, else "fx fy cx cy".
std::string IntrinsicsKey(const DatasetOptions& options);

}  // namespace bbc
