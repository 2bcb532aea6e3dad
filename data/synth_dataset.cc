#include "data/synth_dataset.h"

#include <cmath>
#include <cstdio>
#include <mutex>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "common/check.h"
#include "common/config.h"
#include "common/file_util.h"
#include "common/progress.h"
#include "common/timer.h"
#include "imageio/image_io.h"
#include "synth/mesh.h"
#include "synth/render.h"
#include "synth/trajectory.h"

namespace bbc::synth {

namespace {

std::string FrameName(int index, const char* extension) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06d%s", index, extension);
  return name;
}

void WriteScene(const SynthOptions& options, int index, const std::string& folder,
                ProgressBar& progress) {
  // The camera path sampled at the frame times; the frames rendered by the sequence, so the
  // domain randomization's camera effects and depth sensor apply as in every other format.
  const SynthSequence sequence(options, index, options.fps);
  const Scene& scene = sequence.scene();
  std::vector<StampedPose> poses;
  for (int f = 0; f < options.frames; ++f) {
    poses.push_back({f / options.fps, sequence.path().PoseAt(f / options.fps)});
  }
  const PinholeCamera camera = options.Camera();

  CreateDirectories(folder + "/rgb");
  CreateDirectories(folder + "/depth");
  WriteFileAtomic(folder + "/intrinsics.txt", camera.ToString() + "\n");
  WriteTumTrajectory(folder + "/poses.txt", poses, scene.name + " (bbc synth)");
  WriteJsonFile(folder + "/scene.json", SceneToJson(scene));
  WritePly(folder + "/mesh.ply", TessellateScene(scene, options.mesh_tolerance));

  // Frames in parallel; each render is then single-threaded (nested parallel_for_ runs
  // serially), and the result does not depend on the thread count.
  std::vector<int> preview_ids;
  for (int k = 0; k < options.preview_frames && k < options.frames; ++k) {
    preview_ids.push_back(static_cast<int>(
        std::lround(static_cast<double>(k) * (options.frames - 1) / std::max(1, options.preview_frames - 1))));
  }
  std::vector<cv::Mat> preview(2 * preview_ids.size());
  std::string error;
  std::mutex error_mutex;
  cv::parallel_for_(cv::Range(0, options.frames), [&](const cv::Range& range) {
    for (int f = range.start; f < range.end; ++f) {
      try {
        const RenderedFrame frame = sequence.Render(camera, poses[f].timestamp, static_cast<uint64_t>(f));
        WriteImage(folder + "/rgb/" + FrameName(f, ".png"), frame.bgr);
        WriteDepthPng(folder + "/depth/" + FrameName(f, ".png"), frame.depth, options.depth_scale);
        for (size_t k = 0; k < preview_ids.size(); ++k) {
          if (preview_ids[k] == f) {
            preview[k] = frame.bgr.clone();
            preview[preview_ids.size() + k] = ColorizeDepth(frame.depth, 0.3, 8.0);
          }
        }
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (error.empty()) error = e.what();
      }
      progress.Advance();
    }
  });
  if (!error.empty()) throw Error(error);
  if (!preview_ids.empty()) {
    WriteImage(folder + "/preview.png", MakeMontage(preview, static_cast<int>(preview_ids.size())));
  }
  WriteImage(folder + "/overview.png", RenderOverview(scene));
  WriteImage(folder + "/trajectory.png", DrawTrajectory(scene, poses));
}

}  // namespace

void WriteNative(const SynthOptions& options, const std::string& folder, ProgressBar& progress) {
  Json meta;
  meta["format"] = "bbc-synth-native";
  meta["version"] = 1;
  meta["depth_scale"] = options.depth_scale;
  SynthOptions copy = options;
  meta["synth"] = OptionsToJson(copy);
  meta["camera"] = options.Camera().ToString();
  for (int i = 0; i < options.scenes; ++i) {
    WriteScene(options, i, folder + "/" + SceneName(i), progress);
    meta["scenes"].push_back(SceneName(i));
  }
  WriteJsonFile(folder + "/dataset.json", meta);
}

SynthSummary WriteSynthDataset(const SynthOptions& options, const std::string& out, bool overwrite) {
  return WriteSynthFormat("native", options, out, overwrite);
}

}  // namespace bbc::synth
