#include "data/tum.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "common/check.h"
#include "common/file_util.h"
#include "data/tum_common.h"
#include "data/synth_dataset.h"
#include "imageio/image_io.h"
#include "synth/mesh.h"

namespace bbc {
namespace {

namespace fs = std::filesystem;

std::optional<Pose> CamFromWorld(const std::optional<Pose>& T_world_cam) {
  if (!T_world_cam) return std::nullopt;
  return T_world_cam->Inverse();
}

class TumDataset : public Dataset {
 public:
  explicit TumDataset(const DatasetOptions& options) : options_(options), root_(options.path) {
    if (!fs::is_directory(root_)) {
      BBC_THROW() << root_
                  << ": not a folder (expected a TUM RGB-D sequence with rgb.txt, depth.txt)";
    }
    if (!fs::exists(root_ + "/rgb.txt")) {
      // An empty folder, or the folder above the sequences: name what was expected (and a
      // sequence below, if there is one) before any camera question.
      std::string below;
      std::error_code ec;
      for (const auto& entry : fs::directory_iterator(root_, ec)) {
        if (fs::exists(entry.path() / "rgb.txt") && (below.empty() || entry.path().string() < below)) below = entry.path().string();
      }
      BBC_THROW() << root_ << ": not a TUM sequence: no rgb.txt"
                  << (below.empty() ? std::string(" (a sequence folder holds rgb.txt, depth.txt, rgb/ and depth/)")
                                    : " (it holds sequences: give one, e.g. " + below + ")");
    }
    freiburg_ = FreiburgCameraOf(root_);
    if (!options.intrinsics.empty()) {
      IntrinsicsOverride(options, 640, 480);  // fails early when malformed
    } else if (!freiburg_) {
      BBC_THROW() << root_ << ": no freiburg1/2/3 in the folder name, so the camera is unknown; "
                  << "give it: data.intrinsics = [fx, fy, cx, cy] (bbc train / eval / data), --camera camera.yaml (bbc slam)";
    }
    const std::vector<TumListEntry> rgb = ReadTumList(root_ + "/rgb.txt");
    // Frames are taken in rgb.txt's order: a list out of time order would run a sequence
    // backwards or back and forth.
    for (size_t i = 1; i < rgb.size(); ++i) {
      if (!(rgb[i].time > rgb[i - 1].time)) {
        BBC_THROW() << root_ << "/rgb.txt: timestamp " << rgb[i].stamp << " (entry " << i + 1 << ") is not after "
                    << rgb[i - 1].stamp << " (TUM lists are in increasing time order)";
      }
    }
    const std::vector<TumListEntry> depth = ReadTumList(root_ + "/depth.txt");
    std::vector<TimedPose> gt;  // T_world_cam
    const std::string gt_path = root_ + "/groundtruth.txt";
    if (fs::exists(gt_path)) {
      for (const StampedPose& p : ReadTumTrajectory(gt_path)) {
        gt.push_back({p.timestamp, p.T_cam_world.Inverse()});
      }
      std::stable_sort(gt.begin(), gt.end(),
                       [](const TimedPose& a, const TimedPose& b) { return a.time < b.time; });
    }
    std::vector<double> rgb_times, depth_times;
    for (const TumListEntry& e : rgb) rgb_times.push_back(e.time);
    for (const TumListEntry& e : depth) depth_times.push_back(e.time);
    const auto matches = AssociateByTime(rgb_times, depth_times, options.association_tolerance);
    skipped_ = rgb.size() - matches.size();
    for (size_t i : SelectSplit(matches.size(), options)) {
      const TumListEntry& r = rgb[matches[i].first];
      items_.push_back(
          {r, depth[matches[i].second].file, CamFromWorld(InterpolatePose(gt, r.time, options.pose_tolerance))});
    }
  }

  size_t size() const override { return items_.size(); }
  std::string kind() const override { return "tum"; }
  std::string ShapeKey() const override { return IntrinsicsKey(options_) + "|" + std::to_string(options_.depth_scale); }
  size_t skipped() const override { return skipped_; }

  std::string FrameId(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    return items_[index].rgb.stamp;
  }

  Frame Get(size_t index) const override {
    BBC_CHECK_LT(index, items_.size());
    const Item& item = items_[index];
    const std::string rgb_path = root_ + "/" + item.rgb.file;
    Frame frame;
    frame.image = ReadImage(rgb_path, -1);
    frame.depth = ReadDepthPng(root_ + "/" + item.depth_file, options_.depth_scale > 0 ? options_.depth_scale : kTumDepthScale);
    const int w = frame.image.cols, h = frame.image.rows;
    if (auto camera = IntrinsicsOverride(options_, w, h)) {
      frame.camera = *camera;  // user intrinsics: the images are taken as undistorted
    } else {
      frame.camera = (w == 640 && h == 480) ? freiburg_->camera : freiburg_->camera.Resized(w, h);
      // fr1/fr2 images are raw: undistorted to the same pinhole camera.
      UndistortRegistered(frame, freiburg_->distortion);
    }
    frame.T_cam_world = item.T_cam_world;
    frame.timestamp = item.rgb.time;
    frame.id = item.rgb.stamp;
    ValidateFrame(frame, rgb_path);
    return frame;
  }

 private:
  struct Item {
    TumListEntry rgb;
    std::string depth_file;
    std::optional<Pose> T_cam_world;
  };
  DatasetOptions options_;
  std::string root_;
  std::optional<FreiburgCamera> freiburg_;
  std::vector<Item> items_;
  size_t skipped_ = 0;
};

// Microseconds as TUM writes its stamps: seconds with 6 decimals.
std::string TumStamp(int64_t us) {
  char text[32];
  std::snprintf(text, sizeof(text), "%lld.%06lld", static_cast<long long>(us / 1000000),
                static_cast<long long>(us % 1000000));
  return text;
}

}  // namespace

std::unique_ptr<Dataset> OpenTum(const DatasetOptions& options) {
  return std::make_unique<TumDataset>(options);
}

namespace synth {

void WriteTum(const SynthOptions& options, const std::string& folder, ProgressBar& progress) {
  constexpr int64_t kBaseUs = 1305031100'000000;
  const PinholeCamera camera =
      ScaledCamera(PinholeCamera(535.4, 539.2, 320.1, 247.6, 640, 480), options.format_scale);
  for (int i = 0; i < options.scenes; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "rgbd_dataset_freiburg3_synth_%04d", i);
    const std::string dir = folder + "/" + name;
    CreateDirectories(dir + "/rgb");
    CreateDirectories(dir + "/depth");
    const SynthSequence seq(options, i, 30.0);
    const int64_t start_us = kBaseUs + static_cast<int64_t>(i) * 1000'000000;
    const auto seconds = [start_us](int64_t us) { return (us - start_us) * 1e-6; };
    const std::string bag = std::string("# file: '") + name + ".bag'\n";
    std::string rgb_list = "# color images\n" + bag + "# timestamp filename\n";
    std::string depth_list = "# depth maps\n" + bag + "# timestamp filename\n";
    for (int f = 0; f < options.frames; ++f) {
      Rng rng(HashCombine(seq.scene().seed, 0x7e30000 + f));
      const int64_t rgb_us = start_us + std::llround(f * 1e6 / 30.0) + rng.UniformInt(-2000, 2000);
      const std::string rgb_stamp = TumStamp(rgb_us);
      WriteImage(dir + "/rgb/" + rgb_stamp + ".png", seq.Render(camera, seconds(rgb_us), f).bgr);
      rgb_list += rgb_stamp + " rgb/" + rgb_stamp + ".png\n";
      // ~2 % of the depth maps are missing. Offsets stay below half the frame spacing minus
      // the jitter, so every depth map is nearest to its own image.
      if (f % 50 != 10) {
        const int64_t depth_us =
            rgb_us + rng.UniformInt(2000, 14000) * (rng.UniformInt(0, 1) == 0 ? -1 : 1);
        const std::string depth_stamp = TumStamp(depth_us);
        WriteDepthPng(dir + "/depth/" + depth_stamp + ".png",
                      seq.Render(camera, seconds(depth_us), f).depth, kTumDepthScale);
        depth_list += depth_stamp + " depth/" + depth_stamp + ".png\n";
      }
      progress.Advance();
    }
    WriteFileAtomic(dir + "/rgb.txt", rgb_list);
    WriteFileAtomic(dir + "/depth.txt", depth_list);
    // Motion capture at 100 Hz on its own clock, a little beyond the images at both ends.
    std::string gt = "# ground truth trajectory\n" + bag + "# timestamp tx ty tz qx qy qz qw\n";
    const int samples = static_cast<int>(std::ceil((seq.duration() + 0.05) * 100));
    for (int k = -5; k <= samples; ++k) {
      const int64_t us = start_us + k * 10000 + 3000;
      gt += ToTumLine({us * 1e-6, seq.path().PoseAt(seconds(us))}) + "\n";
    }
    WriteFileAtomic(dir + "/groundtruth.txt", gt);
    // Not part of a real TUM sequence (readers ignore it): the ground-truth surface for the
    // mesh metrics of `bbc slam` (docs/formats.md).
    WritePly(dir + "/mesh.ply", TessellateScene(seq.scene(), options.mesh_tolerance));
  }
}

}  // namespace synth
}  // namespace bbc
