#include "tools/ablate_command.h"

#include <CLI/CLI.hpp>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>

#include "common/check.h"
#include "common/config.h"
#include "common/file_util.h"
#include "common/logging.h"
#include "common/progress.h"
#include "data/dataset.h"
#include "data/synth_dataset.h"
#include "slam_app/ablation.h"
#include "slam_app/pipeline.h"
#include "slam_app/slam_setup.h"
#include "tools/cli_support.h"
#include "tools/net_tools.h"
#include "train/project_config.h"

namespace bbc {

namespace {

// The three networks of the ablation, trained into `dir` (synth/, train_<name>/, models/<name>/)
// from o.train_config; returns the ONNX paths of qu, b and bc.
std::array<std::string, 3> TrainAblationModels(const AblateCommandOptions& o, const std::string& dir) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> variants = {
      {"qu2020_r", {"net.confidence_head=false", "loss.balance_weight=0", "sparse.split=false"}},
      {"balance_only", {"net.confidence_head=false", "sparse.split=false"}},
      {"bbcnet", {}},
  };
  std::array<std::string, 3> models;
  std::string data;
  for (size_t k = 0; k < variants.size(); ++k) {
    const auto& [name, extra] = variants[k];
    std::vector<std::string> overrides = o.train_overrides;
    overrides.insert(overrides.end(), extra.begin(), extra.end());
    ProjectConfig config;
    LoadOptions(o.train_config, overrides, config);
    if (data.empty()) {
      data = dir + "/synth";
      LogInfo("ablate: rendering the training set into " + data);
      synth::WriteSynthFormat("nyu-h5", config.synth, data, true);
    }
    config.data.kind = "nyu-h5";
    config.data.path = data;
    LogInfo("ablate: training " + name + " (" + std::to_string(k + 1) + "/3)");
    const std::string train = dir + "/train_" + name;
    RunTrainCommand(config, train, "", -1);
    RunExportCommand(config, train + "/checkpoints/best.pt", "onnx", dir + "/models/" + name);
    models[k] = dir + "/models/" + name + "/model.onnx";
  }
  return models;
}

}  // namespace

void RunAblateCommand(const AblateCommandOptions& input) {
  AblateCommandOptions o = input;
  for (std::string* config : {&o.config, &o.train_config, &o.synth_config}) *config = ShippedConfigPath(*config);
  CheckOutputApartFromInputs("--out", o.out, {{"--model-qu", o.model_qu}, {"--model-b", o.model_b}, {"--model-bc", o.model_bc},
                                              {"--train-config", o.train_config}, {"--synth-config", o.synth_config},
                                              {"--config", o.config}});
  if (!(o.sequences >= 1 && o.sequences <= 100))
    BBC_THROW() << "--sequences " << o.sequences << ": must be in [1, 100]";
  if (!(o.frames >= 10)) BBC_THROW() << "--frames " << o.frames << ": at least 10 are needed";
  const int given = !o.model_qu.empty() + !o.model_b.empty() + !o.model_bc.empty();
  if (given != 0 && given != 3) {
    BBC_THROW() << "--model-qu, --model-b, --model-bc: give all three or none (none: they are trained)";
  }
  for (const std::string* m : {&o.model_qu, &o.model_b, &o.model_bc}) {
    if (given == 3 && !std::filesystem::is_regular_file(*m)) BBC_THROW() << "model " << *m << ": no such file";
  }
  if (given == 0 && !std::filesystem::is_regular_file(o.train_config)) {
    BBC_THROW() << "--train-config " << o.train_config << ": no such file";
  }
  const SlamOptions base = LoadSlamOptions(o.config, o.overrides);
  ProjectConfig world;
  LoadOptions(o.synth_config, {}, world);
  if (given == 0) {
    // Fails early on a bad key, before the staging folder exists.
    ProjectConfig check;
    try {
      LoadOptions(o.train_config, o.train_overrides, check);
    } catch (const Error& e) {
      std::string message = e.what();
      if (message.rfind("--set ", 0) == 0) message = "--train-set " + message.substr(6);
      throw Error(message);
    }
  }
  StagingDir staging(o.out, o.overwrite);
  if (given == 0) {
    const std::array<std::string, 3> trained = TrainAblationModels(o, staging.path());
    o.model_qu = trained[0];
    o.model_b = trained[1];
    o.model_bc = trained[2];
  }
  AblationInputs inputs;
  inputs.model_qu = o.model_qu;
  inputs.model_b = o.model_b;
  inputs.model_bc = o.model_bc;
  inputs.slam = base;
  inputs.world = world.synth;
  inputs.sequences = o.sequences;
  inputs.seed = o.seed;
  inputs.frames = o.frames;
  ProgressBar progress("ablate", 4 * o.sequences, "runs");
  const AblationTables tables = RunAblation(inputs, staging.path(), [&] { progress.Advance(); });
  const std::string& md = tables.markdown;
  WriteFileAtomic(staging.path() + "/ablation.md", md);
  WriteFileAtomic(staging.path() + "/ablation.csv", tables.csv);
  staging.Commit();
  progress.Finish();
  std::printf("%s\nablate: %s/ablation.md, ablation.csv\n", md.c_str(), o.out.c_str());
}

void AddAblateCommand(CLI::App& app, std::function<void()>& run) {
  CLI::App* cmd = app.add_subcommand("ablate", "The paper's SLAM ablation (Sp, Qu-R, +B, +B,C, +full, +full,M) on "
                                              "synthetic sequences");
  auto options = std::make_shared<AblateCommandOptions>();
  cmd->add_option("--model-qu", options->model_qu,
                  "Exported Qu et al.-R model (no balance loss, no confidence); none of the three: they are trained");
  cmd->add_option("--model-b", options->model_b, "Exported model trained with the balance loss");
  cmd->add_option("--model-bc", options->model_bc, "Exported model with the balance loss and confidence");
  cmd->add_option("--train-config", options->train_config,
                  "Without models: the +B,C network's training config (Qu-R and +B derive from it)")
      ->capture_default_str();
  AddOverrideOption(cmd, "--train-set", options->train_overrides, "Without models: override a training config key");
  cmd->add_option("--sequences", options->sequences, "Synthetic sequences")->capture_default_str();
  cmd->add_option("--seed", options->seed, "Seed of the first sequence's room")->capture_default_str();
  cmd->add_option("--frames", options->frames, "Frames per sequence")->capture_default_str();
  cmd->add_option("--synth-config", options->synth_config, "Config whose synth section renders the sequences")
      ->capture_default_str();
  cmd->add_option("--config", options->config, "SLAM config (section slam)")->capture_default_str();
  AddOverrideOption(cmd, "--set", options->overrides, "Override a SLAM config key");
  cmd->add_option("--out", options->out, "Output folder")->required();
  cmd->add_flag("--overwrite", options->overwrite, "Replace an existing output folder");
  cmd->callback([&run, options] { run = [options] { RunAblateCommand(*options); }; });
}


}  // namespace bbc
