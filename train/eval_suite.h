#pragma once

// The transfer evaluation (docs/design.md, "Measuring transfer"): one model on the data it
// never saw, each set with the nearest and linear fill of the same points beside it —
//
//   (i)   held-out rooms of its training world (synth-stream's test split, or the test split
//         of the dataset it was trained on);
//   (ii)  the unseen world (unseen/unseen_world.h), written by `bbc synth --world unseen`;
//   (iii) the real frames (a folder holding tum-desk/ and/or icl-living-room/, the project's
//         only look at real images: evaluated, never trained or tuned on).
//
// `bbc eval --transfer`, `bbc demo` and scripts/results.sh print these tables.

#include <string>
#include <vector>

#include "common/progress.h"
#include "train/evaluator.h"

namespace bbc {

struct EvalSet {
  std::string name;
  // What the set is, for the table ("held-out rooms of the training world", …).
  std::string what;
  // Its sequences (one or more), read as one dataset.
  std::vector<DatasetOptions> parts;
};

// The real-frame folders this project knows, with their cameras ([fx, fy, cx, cy] at 640×480).
struct RealFrameFolder {
  const char* folder;
  std::vector<double> intrinsics;
  const char* what;
};
const std::vector<RealFrameFolder>& RealFrameFolders();

// The sets above for a model trained with `trained`: (i) always; (ii) when `unseen` names a
// folder holding TUM sequences (or is one); (iii) when `real_frames` is not empty (it must then
// hold at least one known folder). Throws bbc::Error naming the path on a missing folder.
std::vector<EvalSet> TransferSets(const ProjectConfig& trained, const std::string& unseen, const std::string& real_frames);

struct EvalSetResult {
  EvalSet set;
  size_t frames = 0;
  std::vector<EvalRow> rows;
};

// Evaluates `model` on every set with the data-independent settings of `config` (eval:
// protocols, noise, max_images per set; sparse) and the model's own network, fit and geometry
// (as `bbc eval`); synth-stream sets render the model's training world. Shows a progress bar.
// `picture` receives the first `pictures` frames of each set's first setting.
using SetPictureFn = std::function<void(size_t set, int index, const EvalPicture&)>;
std::vector<EvalSetResult> EvaluateSets(const EvalModel& model, const ProjectConfig& config,
                                        const std::vector<EvalSet>& sets, int pictures = 0,
                                        const SetPictureFn& picture = nullptr);

// A summary (every set: network, nearest and linear fill per setting, and the network's RMSE
// as a multiple of the linear fill's), then each set's full tables.
std::string SuiteMarkdown(const std::vector<EvalSetResult>& results);
// EvalCsv's columns with the set's name first.
std::string SuiteCsv(const std::vector<EvalSetResult>& results);

}  // namespace bbc
