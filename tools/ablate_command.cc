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
#include "tools/cli_support.h"
#include "tools/net_tools.h"
#include "data/dataset.h"
#include "data/synth_dataset.h"
#include "mapping/pipeline.h"
#include "mapping/slam_setup.h"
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
  // The rows: which model, which stage, all or confident pixels, and which APE.
  struct Row {
    std::string name, run, stage;
    bool confident;
    std::string ape;
  };
  const std::vector<Row> rows = {
      {"Sp (map points)", "qu", "Sp", false, "frames"},
      {"Qu-R", "qu", "network fit", false, "frames"},
      {"+B", "b", "network fit", false, "frames"},
      {"+B,C", "full", "network fit", true, "frames"},
      {"+full (LBA + GBA)", "full", "after GBA", true, "keyframes_final"},
      {"+full,M (marginalization)", "full_m", "after GBA", true, "keyframes_final"},
      {"linear fill (baseline)", "qu", "linear fill", false, "frames"},
      {"linear fill, +B,C's confident pixels", "full", "linear fill", true, "frames"},
  };
  std::vector<std::vector<std::pair<double, double>>> cells(rows.size());
  ProgressBar progress("ablate", 4 * o.sequences, "runs");
  for (int k = 0; k < o.sequences; ++k) {
    DatasetOptions data;
    data.kind = "tum";
    data.path = synth::WriteSynthSequence(world.synth, o.frames, o.seed + k, staging.path() + "/sequence_" + std::to_string(k));
    const auto sequence = OpenDataset(data);
    const cv::Size size = sequence->Get(0).image.size();
    std::map<std::string, Json> metrics;
    for (const std::string name : {"qu", "b", "full", "full_m"}) {
      SlamOptions options = base;
      options.global_ba = name == "full" || name == "full_m";
      options.optimizer.marginalize = name == "full_m";
      SlamRun run = NetworkRun(name == "qu" ? o.model_qu : name == "b" ? o.model_b : o.model_bc, size);
      run.sequence = sequence.get();
      run.ground_truth_mesh = data.path + "/mesh.ply";
      run.out = staging.path() + "/runs/sequence_" + std::to_string(k) + "_" + name;
      metrics[name] = RunSlam(run, options).metrics;
      progress.Advance();
    }
    for (size_t r = 0; r < rows.size(); ++r) {
      const Json& m = metrics.at(rows[r].run);
      const double rmse = m.at("depth").at(rows[r].stage).at(rows[r].confident ? "confident" : "all").at("rmse_m");
      // A run with fewer than 3 (key)frames has no APE: NaN, written as "nan".
      const bool has_ape = m.contains("ape") && m.at("ape").contains(rows[r].ape);
      cells[r].emplace_back(rmse, has_ape ? m.at("ape").at(rows[r].ape).at("rmse").get<double>()
                                          : std::numeric_limits<double>::quiet_NaN());
    }
  }
  std::string md = "| row |", rule = "|---|", csv = "row";
  for (int k = 0; k < o.sequences; ++k) {
    md += " seq " + std::to_string(k) + " depth RMSE (m) | seq " + std::to_string(k) + " APE (m) |";
    rule += "---|---|";
    csv += ",seq" + std::to_string(k) + "_depth_rmse_m,seq" + std::to_string(k) + "_ape_m";
  }
  md += " mean depth RMSE (m) | mean APE (m) |\n" + rule + "---|---|\n";
  csv += ",mean_depth_rmse_m,mean_ape_m\n";
  for (size_t r = 0; r < rows.size(); ++r) {
    double depth = 0, ape = 0;
    md += "| " + rows[r].name + " |";
    csv += rows[r].name;
    for (const auto& [d, a] : cells[r]) {
      char cell[64];
      std::snprintf(cell, sizeof(cell), " %.4f | %.4f |", d, a);
      md += cell;
      std::snprintf(cell, sizeof(cell), ",%.6f,%.6f", d, a);
      csv += cell;
      depth += d / o.sequences;
      ape += a / o.sequences;
    }
    char cell[96];
    std::snprintf(cell, sizeof(cell), " %.4f | %.4f |\n", depth, ape);
    md += cell;
    std::snprintf(cell, sizeof(cell), ",%.6f,%.6f\n", depth, ape);
    csv += cell;
  }
  md += "\nDepth RMSE over the keyframes against the ground-truth depth: all pixels for Sp (at the map points), "
        "Qu-R, +B and the first linear-fill row; confident pixels (confidence > slam.optimizer.min_confidence) from "
        "+B,C on and in the last row (the fill on the pixels +B,C keeps). "
        "APE: every frame of the front end, or the keyframes after GBA for the +full rows (" +
        std::string(base.frontend.mode == "mono" ? "Sim(3) alignment; depths median-scaled per keyframe, the monocular "
                                                   "map's scale being free"
                                                 : "SE(3) alignment") +
        "). Front end: " + base.frontend.mode + ".\n";
  WriteFileAtomic(staging.path() + "/ablation.md", md);
  WriteFileAtomic(staging.path() + "/ablation.csv", csv);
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
