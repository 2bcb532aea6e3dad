#pragma once

// The SLAM pipeline of `bbc slam` (docs/design.md, "SLAM integration"; the paper's §4 and
// Fig. 2): sequence → front end (frontend/odometry.h) → per keyframe the map points' depths
// as sparse input → the network on its own thread (InferenceWorker; the tracker does not
// wait for it unless its queue is full) → bases and confidence → the single-frame fit of the
// weights (paper Eq. (4)–(6)) → LBA over the window → marginalization of the keyframe that
// leaves → GBA (poses, weights, map points) at the end → TSDF fusion of the optimized depths
// → outputs, metrics and report.html. No LibTorch: the network comes in as a function.
//
// Stages reported for every keyframe (Stage): "Sp" (the map points' own depths, at their
// pixels), "nearest fill" / "linear fill" of the same points (the baselines of every table),
// "network fit", "after LBA" (each keyframe's weights when LBA last touched it), "after GBA",
// and their bound "best fit of the bases" (Stage::kBestFit).
//
// The dense back end is the plug-in class a host SLAM uses (plugin/dense_mapper.h): RunSlam is
// our front end driving it, as a host would.

#include <cstdint>
#include <optional>
#include <opencv2/core.hpp>
#include <string>

#include "common/json_io.h"
#include "common/options.h"
#include "frontend/odometry.h"
#include "plugin/dense_mapper.h"
#include "runtime/model.h"

namespace bbc {

class Dataset;

// `bbc slam`'s options: the plug-in's (DenseMapperOptions: optimizer, pixels, fusion,
// min_sparse_points, inference_queue, local_ba, at the slam. level) and the front end's and
// run's own.
struct SlamOptions : DenseMapperOptions {
  FrontendOptions frontend;
  // Run GBA at the end (with the map points' positions); not in gt-pose, where the poses are
  // the ground truth ("after GBA" is then the LBA estimate).
  bool global_ba = true;
  // In mono, GBA's map-point priors have this σ (map units) instead of
  // optimizer.point_prior_sigma: at 5 cm the window's points and poses drift together and the
  // keyframe APE after GBA rises further above the front end's than at 1 cm, while in rgbd
  // 1 cm made one sequence worse than its front end (measured: docs/design.md, "SLAM
  // integration").
  double mono_point_prior_sigma = 0.01;
  // Frames read from the sequence (0 = all).
  int max_frames = 0;
  // Keyframes shown in the report's strip.
  int report_keyframes = 6;
  // Mesh metrics: F-score threshold (metres) and samples per mesh.
  double mesh_threshold = 0.05;
  int mesh_samples = 100000;
  void Visit(OptionsVisitor& v);
  // "" when valid, else "<key> = value: must be …" (nested ones as frontend.<key>,
  // optimizer.<key>, …; the holder adds "slam.": common/options.h).
  std::string Validate() const;
};

// The stages every keyframe's depth is reported at (metrics.json's "depth" keys; StageName).
// kBestFit is no stage of the method but its bound: the weights fitted by least squares to
// every ground-truth pixel, the lowest RMSE over all pixels any weights of these bases give
// (what LBA and GBA could reach at most, also against the median-scaled mono stages; it
// bounds only that RMSE, and it needs the ground truth, so only evaluation has it).
enum class Stage { kSparse, kNearestFill, kLinearFill, kNetworkFit, kAfterLba, kAfterGba, kBestFit };
inline constexpr Stage kStages[] = {Stage::kSparse,     Stage::kNearestFill, Stage::kLinearFill, Stage::kNetworkFit,
                                    Stage::kAfterLba,    Stage::kAfterGba,    Stage::kBestFit};
// "Sp", "nearest fill", "linear fill", "network fit", "after LBA", "after GBA",
// "best fit of the bases".
const char* StageName(Stage stage);

struct SlamRun {
  // The sequence, in order; frames need depth in rgbd and a ground-truth pose in gt-pose.
  const Dataset* sequence = nullptr;
  // The network with its input size and fit rule (runtime/model.h): bases and confidence of
  // keyframe `id` (its frame index) from the grey image and the sparse depth. Runs on the
  // mapper's worker thread.
  std::optional<Model> model;
  // Ground-truth mesh for the mesh metrics ("" = none).
  std::string ground_truth_mesh;
  // Written through a staging folder: on an error nothing is left and an existing `out` is
  // untouched; an existing `out` is replaced only with `overwrite`.
  std::string out;
  bool overwrite = false;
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
