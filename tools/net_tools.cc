#include "tools/net_tools.h"

#include <torch/torch.h>

#include "common/check.h"
#include "common/config.h"
#include <filesystem>
#include <optional>
#include "common/file_util.h"
#include "common/progress.h"
#include "export/export_model.h"
#include "imageio/image_io.h"
#include "net/bbcnet.h"
#include "train/checkpoint.h"
#include "train/eval_suite.h"
#include "train/evaluator.h"
#include "train/trainer.h"

namespace bbc {

void SetTorchThreads(int threads) { torch::set_num_threads(threads); }

Json NetInfo(const ProjectConfig& config, int height, int width) {
  torch::NoGradGuard no_grad;
  BBCNet net(config.net);
  net->eval();
  const torch::Tensor gray = torch::zeros({1, 1, height, width});
  const torch::Tensor sparse = torch::zeros({1, 1, height, width});
  FlopScope flops;
  const BBCNetOutput out = net->forward(gray, sparse);
  const auto shape = [](const torch::Tensor& t) {
    return t.defined() ? Json(t.sizes().vec()) : Json(nullptr);
  };
  return {{"parameters", net->NumParameters()},
          {"parameters_millions", net->NumParameters() / 1e6},
          {"gflops", flops.flops() / 1e9},
          {"stride", config.net.Stride()},
          {"input_gray", shape(gray)},
          {"input_sparse", shape(sparse)},
          {"output_bases", shape(out.bases)},
          {"output_confidence", shape(out.confidence)}};
}

void RunTrainCommand(const ProjectConfig& config, const std::string& out, const std::string& resume,
                     int64_t max_steps) {
  TrainRun run;
  run.out = out;
  run.resume = resume;
  run.max_steps = max_steps;
  run.distributed = DistributedFromEnvironment();
  // One run at a time writes a training folder (the other ranks of a distributed run only read it).
  std::optional<OutputLock> lock;
  if (run.distributed.rank == 0) lock.emplace(out);
  const TrainSummary s = Train(config, run);
  if (run.distributed.rank != 0) return;
  std::printf("train: %lld steps (%lld skipped as non-finite, %lld images replaced), best validation RMSE %.4f m, "
              "%.1f s (%.1f %% waiting for data) -> %s\n",
              static_cast<long long>(s.steps), static_cast<long long>(s.nonfinite),
              static_cast<long long>(s.rejected), s.best_val_rmse, s.seconds,
              100.0 * s.data_wait_seconds / std::max(s.seconds, 1e-9), s.last_checkpoint.c_str());
}


void RunEvalCommand(const ProjectConfig& config, const std::string& model_path, const std::string& out,
                    bool overwrite) {
  // eval.md and eval.csv are staged together: a kill leaves the old pair or the new one.
  StagingDir staging(out, overwrite);
  const EvalModel model = OpenEvalModel(model_path);
  const ProjectConfig& trained = model.trained;
  const ForwardFn& forward = model.forward;
  // The network, fit and loss settings come from the model; data, sparse and eval from here.
  // The geometry (augment.resize_height) too: the frames are evaluated at the scale the
  // network was trained at (EvalGeometry).
  ProjectConfig used = config;
  used.net = trained.net;
  used.fit = trained.fit;
  used.loss = trained.loss;
  used.augment = trained.augment;
  // A stream's held-out rooms are those of the world the model was trained on.
  used.synth = trained.synth;
  const auto dataset = OpenDataset(used.data, &used.synth);
  if (dataset->streamed()) {
    BBC_THROW() << "data.kind = " << used.data.kind << ", data.split = " << used.data.split
                << ": the training stream has no end; evaluate its held-out rooms (--split test)";
  }
  const auto settings = EvalSettings(used.eval);
  const int images = used.eval.max_images > 0 ? std::min<int>(used.eval.max_images, dataset->size())
                                              : static_cast<int>(dataset->size());
  ProgressBar progress("eval", static_cast<int64_t>(settings.size()) * images, "images");
  const auto rows = Evaluate(forward, *dataset, used, settings, used.eval.max_images, &progress);
  progress.Finish();
  if (rows.empty() || rows[0].images == 0) {
    BBC_THROW() << used.data.path << ": no frame could be evaluated (" << dataset->size()
                << " in the split; every one unreadable, without valid depth or without enough sparse points)";
  }
  const std::string markdown = EvalMarkdown(rows);
  WriteFileAtomic(staging.path() + "/eval.md", "# Evaluation of " + model_path + " on " + used.data.kind + " " +
                                                   used.data.path + " (" + used.data.split + ")\n\n" + markdown);
  WriteFileAtomic(staging.path() + "/eval.csv", EvalCsv(rows));
  staging.Commit();
  std::printf("%s\nwritten: %s/eval.md, %s/eval.csv\n", markdown.c_str(), out.c_str(), out.c_str());
}

void RunTransferEvalCommand(const ProjectConfig& config, const std::string& model_path, const std::string& unseen,
                            const std::string& real_frames, const std::string& out, bool overwrite) {
  // eval.md, eval.csv and pictures/ are staged together: a kill leaves the old set or the new one.
  StagingDir staging(out, overwrite);
  const EvalModel model = OpenEvalModel(model_path);
  const std::vector<EvalSet> sets = TransferSets(model.trained, unseen, real_frames);
  // Pictures of the first frames of each set (every real frame: there are few).
  std::vector<std::pair<std::string, cv::Mat>> pictures;
  const auto results = EvaluateSets(model, config, sets, 8, [&](size_t set, int index, const EvalPicture& p) {
    std::string name = sets[set].name;
    for (char& c : name) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    char file[160];
    std::snprintf(file, sizeof(file), "%s_%02d.png", name.c_str(), index);
    pictures.emplace_back(file, PredictionPicture(p));
  });
  CreateDirectories(staging.path() + "/pictures");
  for (const auto& [file, image] : pictures) WriteImage(staging.path() + "/pictures/" + file, image);
  const std::string markdown = SuiteMarkdown(results);
  WriteFileAtomic(staging.path() + "/eval.md", "# Transfer evaluation of " + model_path + "\n\n" + markdown);
  WriteFileAtomic(staging.path() + "/eval.csv", SuiteCsv(results));
  staging.Commit();
  std::printf("%s\nwritten: %s/eval.md, %s/eval.csv, %s/pictures/\n", markdown.c_str(), out.c_str(), out.c_str(),
              out.c_str());
}

void RunExportCommand(const ProjectConfig& config, const std::string& checkpoint, const std::string& format,
                      const std::string& out, bool overwrite) {
  // Both model files are staged in one folder and moved into place together: a kill leaves the
  // old export or the new one, never model.onnx without model.pt.
  StagingDir staging(out, overwrite);
  ProjectConfig resolved = config;
  BBCNet model{nullptr};
  if (!checkpoint.empty()) {
    model = LoadModel(checkpoint, &resolved);
  } else {
    torch::manual_seed(config.train.seed);
    model = BBCNet(config.net);
  }
  ExportModel(model, OptionsToYaml(resolved), format, staging.path());
  staging.Commit();
  std::printf("export: %s (%.2f M parameters, %d bases, stride %d) -> %s%s%s\n",
              checkpoint.empty() ? "freshly initialized weights" : checkpoint.c_str(), model->NumParameters() / 1e6,
              resolved.net.num_bases, resolved.net.Stride(), out.c_str(),
              format != "torchscript" ? " model.onnx" : "", format != "onnx" ? " model.pt" : "");
}

}  // namespace bbc
