#pragma once

// `bbc ablate`: the paper's SLAM ablation on synthetic sequences (trains its models: LibTorch).

#include <functional>

#include "common/json_io.h"
#include "data/synth_dataset.h"
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace bbc {

struct AblateCommandOptions {
  // Exported models: Qu et al.-R (no balance loss, no confidence), balanced training (+B),
  // and balanced training with confidence (+B,C, and the optimization rows). All three or
  // none: with none, the three are trained (see train_config) and exported into out/models.
  std::string model_qu, model_b, model_bc;
  // Training when no model is given: train_config (and its overrides) is the +B,C network;
  // Qu-R adds net.confidence_head=false, loss.balance_weight=0, sparse.split=false, and +B
  // the same with the config's balance weight. Its synth section renders the training set
  // (the sparse-to-dense NYUv2 layout, as bbc demo does).
  std::string train_config = "configs/demo.yaml";
  std::vector<std::string> train_overrides;
  // Synthetic TUM sequences (rooms never seen in training: seeds seed, seed + 1, …).
  int sequences = 3;
  int seed = 101;
  int frames = 90;
  // The synthetic world's options (section synth) and the SLAM config.
  std::string synth_config = "configs/demo.yaml";
  std::string config = "configs/slam.yaml";
  std::vector<std::string> overrides;
  std::string out;
  bool overwrite = false;
};

// `bbc ablate`: the paper's Tables 7–8 on synthetic sequences (rows Sp, Qu-R, +B, +B,C,
// +full, +full,M; depth RMSE and APE per sequence) into ablation.md and ablation.csv.
void RunAblateCommand(const AblateCommandOptions& options);

// Registers `ablate`; its callback sets `run`.
void AddAblateCommand(CLI::App& app, std::function<void()>& run);

}  // namespace bbc
