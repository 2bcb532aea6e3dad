#pragma once

// The SLAM pipeline of `bbc slam` (docs/design.md, "SLAM integration"; the paper's §4 and
// Fig. 2): sequence → front end (frontend/odometry.h) → per keyframe the map points' depths
// as sparse input → the network on its own thread (InferenceWorker; the tracker does not
// wait for it unless its queue is full) → bases and confidence → the single-frame fit of the
// weights (paper Eq. (4)–(6)) → LBA over the window → marginalization of the keyframe that
// leaves → GBA (poses, weights, map points) at the end → TSDF fusion of the optimized depths
// → outputs, metrics and report.html. No LibTorch: the network comes in as a function.
//
// Stages reported for every keyframe: "Sp" (the map points' own depths, at their pixels),
// "nearest fill" / "linear fill" of the same points (the baselines of every table),
// "network fit", "after LBA" (each keyframe's weights when LBA last touched it), "after GBA".

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "common/json_io.h"
#include "common/options.h"
#include "frontend/odometry.h"
#include "mesh/mesh.h"
#include "runtime/inference_worker.h"
#include "slam/optimizer.h"
#include "slam/pixel_selection.h"

namespace bbc {

class Dataset;

struct SlamOptions {
  // The defaults of configs/slam.yaml: relative factors with σ = 0.3 m (with the library's
  // 0.05 m they outweigh the map points and the weights drift; docs/design.md).
  SlamOptions() { optimizer.relative_sigma = 0.3; }
  FrontendOptions frontend;
  // optimizer.min_confidence also masks every output and gates the single-frame fit (the
  // paper's confidence masking; one key for all of them).
  OptimizerOptions optimizer;
  // Samples of the relative depth factors per keyframe (slam/pixel_selection.h).
  PixelSelectionOptions pixels;
  FusionOptions fusion;
  // Keyframes with fewer map-point depths than this get no dense depth (counted).
  int min_sparse_points = 16;
  // Run GBA at the end (with the map points' positions); not in gt-pose, where the poses are
  // the ground truth ("after GBA" is then the LBA estimate).
  bool global_ba = true;
  // Keyframes whose network prediction may wait at once; a full queue blocks the tracker.
  int inference_queue = 4;
  // Frames read from the sequence (0 = all).
  int max_frames = 0;
  // Keyframes shown in the report's strip.
  int report_keyframes = 6;
  // Mesh metrics: F-score threshold (metres) and samples per mesh.
  double mesh_threshold = 0.05;
  int mesh_samples = 100000;
  void Visit(OptionsVisitor& v);
  // "" when valid, else "slam.<key> = value: must be …" (nested sections included).
  std::string Validate() const;
};

struct SlamRun {
  // The sequence, in order; frames need depth in rgbd and a ground-truth pose in gt-pose.
  const Dataset* sequence = nullptr;
  // Bases and confidence of keyframe `id` (its frame index) from the grey image and the
  // sparse depth, both at `network_size` (see Predictor::Predict). Runs on the worker thread.
  InferenceWorker::PredictFunction predict;
  // The network's input size; the images are resized to it (empty: the image size).
  cv::Size network_size;
  // Ground-truth mesh for the mesh metrics ("" = none).
  std::string ground_truth_mesh;
  // Written through a staging folder: on an error nothing is left and an existing `out` is
  // untouched; an existing `out` is replaced only with `overwrite`.
  std::string out;
  bool overwrite = false;
  // Shown in the report (e.g. the model's path).
  std::string model_name;
};

struct SlamSummary {
  // What metrics.json holds.
  Json metrics;
  // The metrics table as Markdown (what the terminal shows).
  std::string table;
  std::string out;
  int frames = 0, keyframes = 0;
};

// Runs the pipeline. Throws bbc::Error with one line naming the frame, file or option on bad
// input (an empty or too short sequence, a missing depth in rgbd, a missing pose in gt-pose,
// a textureless start, a network output of the wrong size).
SlamSummary RunSlam(const SlamRun& run, const SlamOptions& options);

}  // namespace bbc
