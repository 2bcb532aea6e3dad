#include "data/tum.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>

#include "common/check.h"
#include "common/file_util.h"
#include "data/parse.h"
#include "data/synth_dataset.h"
#include "imageio/image_io.h"
#include "synth/mesh.h"

namespace bbc {
namespace {

namespace fs = std::filesystem;

constexpr double kDepthScale = 5000.0;

struct ListEntry {
  double time = 0.0;
  // The timestamp as written (the frame id).
  std::string stamp;
  std::string file;
};

// rgb.txt / depth.txt: "timestamp path" lines, '#' comments.
std::vector<ListEntry> ReadList(const std::string& path) {
  std::ifstream in(path);
  if (!in) BBC_THROW() << path << ": cannot open TUM list (lines 'timestamp path')";
  std::vector<ListEntry> entries;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream s(line);
    ListEntry e;
    std::string rest;
    if (!(s >> e.stamp) || e.stamp[0] == '#') continue;
    if (!ParseFiniteDouble(e.stamp, &e.time) || !(s >> e.file) || (s >> rest)) {
      BBC_THROW() << path << ":" << number << ": expected 'timestamp path', got '" << line << "'";
    }
    entries.push_back(e);
  }
  return entries;
}

// TUM's associate.py: all (rgb, depth) pairs within the tolerance, matched greedily by time
// difference, one-to-one. Returns (rgb, depth) index pairs in rgb order.
std::vector<std::pair<size_t, size_t>> Associate(const std::vector<ListEntry>& rgb,
                                                 const std::vector<ListEntry>& depth,
                                                 double tolerance) {
  std::vector<size_t> by_time(depth.size());
  for (size_t d = 0; d < depth.size(); ++d) by_time[d] = d;
  std::sort(by_time.begin(), by_time.end(),
            [&](size_t a, size_t b) { return depth[a].time < depth[b].time; });
  std::vector<std::tuple<double, size_t, size_t>> candidates;
  for (size_t r = 0; r < rgb.size(); ++r) {
    auto it = std::lower_bound(by_time.begin(), by_time.end(), rgb[r].time - tolerance,
                               [&](size_t d, double t) { return depth[d].time < t; });
    for (; it != by_time.end() && depth[*it].time <= rgb[r].time + tolerance; ++it) {
      candidates.emplace_back(std::abs(depth[*it].time - rgb[r].time), r, *it);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> rgb_used(rgb.size()), depth_used(depth.size());
  std::vector<std::pair<size_t, size_t>> matches;
  for (const auto& [diff, r, d] : candidates) {
    if (rgb_used[r] || depth_used[d]) continue;
    rgb_used[r] = depth_used[d] = true;
    matches.emplace_back(r, d);
  }
  std::sort(matches.begin(), matches.end());
  return matches;
}

std::optional<Pose> CamFromWorld(const std::optional<Pose>& T_world_cam) {
  if (!T_world_cam) return std::nullopt;
  return T_world_cam->Inverse();
}

// The Freiburg camera named by the sequence folder (640×480) with its published
// distortion (k1 k2 p1 p2 k3; fr3 images are already undistorted), nullopt for none.
struct Freiburg {
  PinholeCamera camera;
  std::vector<double> distortion;
};

std::optional<Freiburg> FreiburgCamera(const std::string& folder) {
  fs::path p = fs::absolute(fs::path(folder)).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  const std::string name = p.filename().string();
  if (name.find("freiburg1") != std::string::npos) {
    return Freiburg{PinholeCamera(517.3, 516.5, 318.6, 255.3, 640, 480),
                    {0.262383, -0.953104, -0.005358, 0.002628, 1.163314}};
  }
  if (name.find("freiburg2") != std::string::npos) {
    return Freiburg{PinholeCamera(520.9, 521.0, 325.1, 249.7, 640, 480),
                    {0.231222, -0.784899, -0.003257, -0.000105, 0.917205}};
  }
  if (name.find("freiburg3") != std::string::npos) {
    return Freiburg{PinholeCamera(535.4, 539.2, 320.1, 247.6, 640, 480), {}};
  }
  return std::nullopt;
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
    freiburg_ = FreiburgCamera(root_);
    if (!options.intrinsics.empty()) {
      IntrinsicsOverride(options, 640, 480);  // fails early when malformed
    } else if (!freiburg_) {
      BBC_THROW() << root_ << ": no freiburg1/2/3 in the folder name, so the camera is unknown; "
                  << "give it: data.intrinsics = [fx, fy, cx, cy] (bbc train / eval / data), --camera camera.yaml (bbc slam)";
    }
    const std::vector<ListEntry> rgb = ReadList(root_ + "/rgb.txt");
    // Frames are taken in rgb.txt's order: a list out of time order would run a sequence
    // backwards or back and forth.
    for (size_t i = 1; i < rgb.size(); ++i) {
      if (!(rgb[i].time > rgb[i - 1].time)) {
        BBC_THROW() << root_ << "/rgb.txt: timestamp " << rgb[i].stamp << " (entry " << i + 1 << ") is not after "
                    << rgb[i - 1].stamp << " (TUM lists are in increasing time order)";
      }
    }
    const std::vector<ListEntry> depth = ReadList(root_ + "/depth.txt");
    std::vector<TimedPose> gt;  // T_world_cam
    const std::string gt_path = root_ + "/groundtruth.txt";
    if (fs::exists(gt_path)) {
      for (const StampedPose& p : ReadTumTrajectory(gt_path)) {
        gt.push_back({p.timestamp, p.T_cam_world.Inverse()});
      }
      std::stable_sort(gt.begin(), gt.end(),
                       [](const TimedPose& a, const TimedPose& b) { return a.time < b.time; });
    }
    const auto matches = Associate(rgb, depth, options.association_tolerance);
    skipped_ = rgb.size() - matches.size();
    for (size_t i : SelectSplit(matches.size(), options)) {
      const ListEntry& r = rgb[matches[i].first];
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
    frame.depth = ReadDepthPng(root_ + "/" + item.depth_file, options_.depth_scale > 0 ? options_.depth_scale : kDepthScale);
    const int w = frame.image.cols, h = frame.image.rows;
    if (auto camera = IntrinsicsOverride(options_, w, h)) {
      frame.camera = *camera;  // user intrinsics: the images are taken as undistorted
    } else {
      frame.camera = (w == 640 && h == 480) ? freiburg_->camera : freiburg_->camera.Resized(w, h);
      if (!freiburg_->distortion.empty()) {
        // fr1/fr2 images are raw: undistort the image (bilinear) and the registered depth
        // (nearest, no mixing across edges) to the same pinhole camera.
        const cv::Matx33d K(frame.camera.fx(), 0, frame.camera.cx(), 0, frame.camera.fy(),
                            frame.camera.cy(), 0, 0, 1);
        cv::Mat map_x, map_y, image, depth;
        cv::initUndistortRectifyMap(K, freiburg_->distortion, cv::noArray(), K, frame.image.size(),
                                    CV_32FC1, map_x, map_y);
        cv::remap(frame.image, image, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
        if (frame.depth.size() == frame.image.size()) {
          cv::remap(frame.depth, depth, map_x, map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
          frame.depth = depth;
        }
        frame.image = image;
      }
    }
    frame.T_cam_world = item.T_cam_world;
    frame.timestamp = item.rgb.time;
    frame.id = item.rgb.stamp;
    ValidateFrame(frame, rgb_path);
    return frame;
  }

 private:
  struct Item {
    ListEntry rgb;
    std::string depth_file;
    std::optional<Pose> T_cam_world;
  };
  DatasetOptions options_;
  std::string root_;
  std::optional<Freiburg> freiburg_;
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
                      seq.Render(camera, seconds(depth_us), f).depth, kDepthScale);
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
