#pragma once

// The paper's SLAM ablation (its Tables 7–8; docs/design.md, "SLAM integration") on our
// pipeline: per synthetic sequence four `RunSlam` runs — Qu-R's model, +B's, and +B,C's with
// LBA + GBA with and without marginalization — and the rows Sp, Qu-R, +B, +B,C, +full, +full,M
// and the linear fill, each a (run, stage, pixels, APE) of the runs' metrics.json. What
// `bbc ablate` runs once it has the three models (it trains them when none are given).
// No LibTorch.

#include <functional>
#include <string>
#include <vector>

#include "slam_app/pipeline.h"
#include "synth/world.h"

namespace bbc {

// One row of the table: the run it reads ("qu", "b", "full", "full_m"), the depth stage
// (metrics.json's "depth" key), all or the confident pixels, and the APE ("frames" or
// "keyframes_final").
struct AblationRow {
  std::string name, run, stage;
  bool confident = false;
  std::string ape;
};
// The paper's rows, then the linear fill on all pixels and on +B,C's confident ones.
const std::vector<AblationRow>& AblationRows();

struct AblationInputs {
  // Exported models: Qu et al.-R, +B and +B,C (model.onnx or model.pt).
  std::string model_qu, model_b, model_bc;
  // The SLAM options of every run (each run sets global_ba and optimizer.marginalize).
  SlamOptions slam;
  // The synthetic world of the sequences, `sequences` of them (rooms seed, seed + 1, …) of
  // `frames` frames.
  synth::SynthOptions world;
  int sequences = 3, seed = 101, frames = 90;
};

struct AblationTables {
  // ablation.md (the table and what its rows measure) and ablation.csv.
  std::string markdown, csv;
};

// Writes each sequence to dir/sequence_<k> and each run to dir/runs/sequence_<k>_<run>;
// `after_run` is called after each of the 4 · sequences runs. Throws bbc::Error as RunSlam does.
AblationTables RunAblation(const AblationInputs& inputs, const std::string& dir, const std::function<void()>& after_run);

}  // namespace bbc
