#include "tools/demo.h"

#include <cstdio>
#include <opencv2/core/utility.hpp>
#include <vector>
#include <filesystem>

#include "common/check.h"
#include "common/config.h"
#include "common/file_util.h"
#include "common/logging.h"
#include "common/process.h"
#include "common/progress.h"
#include "data/synth_dataset.h"
#include "tools/cli_support.h"
#include "tools/net_tools.h"
#include "tools/slam_run.h"
#include "unseen/unseen_world.h"

namespace bbc {

void RunDemo(const ProjectConfig& input, const DemoOptions& options) {
  CreateDirectories(options.out);
  ProjectConfig config = input;
  WriteFileAtomic(options.out + "/config.yaml", OptionsToYaml(config));
  std::error_code ec;
  const bool real = !options.real_frames.empty() && std::filesystem::is_directory(options.real_frames, ec);

  LogInfo("demo 1/5: pictures of the training world, and the unseen world's sequences (never trained on)");
  // Preview pictures of the training world (the native writer draws them; one room is enough).
  synth::SynthOptions preview = config.synth;
  preview.scenes = 1;
  preview.frames = std::min(preview.frames, 30);
  synth::WriteSynthFormat("native", preview, options.out + "/preview", true);
  unseen::UnseenOptions unseen;
  unseen.sequences = options.unseen_sequences;
  unseen.frames = options.unseen_frames;
  unseen.seed = config.synth.seed + 100;
  unseen.scale = 0.5;
  unseen::WriteUnseenDataset(unseen, options.out + "/unseen", true);
  unseen::UnseenOptions sequence = unseen;
  sequence.sequences = 1;
  sequence.frames = options.sequence_frames;
  sequence.seed = config.synth.seed + 200;
  const std::string slam_sequence = unseen::WriteUnseenDataset(sequence, options.out + "/sequence", true);

  LogInfo("demo 2/5: training the tiny BBC-Net on the " + config.data.kind + " data");
  const std::string train = options.out + "/train";
  // The demo's own run of an earlier demo is replaced (bbc train refuses to mix two runs), and
  // only a run: a folder bbc did not write stays.
  if (std::filesystem::exists(train, ec)) {
    if (!std::filesystem::exists(train + "/" + kOutputMarker, ec)) {
      BBC_THROW() << train << ": holds what bbc train did not write (no " << kOutputMarker
                  << "); remove it yourself or choose another --out";
    }
    std::filesystem::remove_all(train);
  }
  RunTrainCommand(config, train, "", -1);

  LogInfo("demo 3/5: evaluating on data the network never saw");
  if (!real) std::printf("demo: no real frames at '%s' (--real-frames): rows (iii) left out\n", options.real_frames.c_str());
  RunTransferEvalCommand(config, train + "/checkpoints/best.pt", options.out + "/unseen", real ? options.real_frames : "",
                         options.out + "/eval", /*overwrite=*/true);
  // The released model (models/README.md: the same recipe trained 5.3x longer) on the same sets,
  // so that a user sees what the demo's 12 minutes give against what ships.
  // Its checkpoint (it carries the training world that the held-out rooms come from) for the
  // evaluation, its export for SLAM.
  const std::string released = ShippedConfigPath(kReleasedModel);
  const std::string released_checkpoint = ShippedConfigPath(kReleasedCheckpoint);
  const bool has_released = std::filesystem::is_regular_file(released, ec);
  if (has_released && std::filesystem::is_regular_file(released_checkpoint, ec)) {
    std::printf("demo: the released model %s on the same sets (beside the demo's own above):\n",
                released_checkpoint.c_str());
    std::fflush(stdout);
    RunTransferEvalCommand(config, released_checkpoint, options.out + "/unseen", real ? options.real_frames : "",
                           options.out + "/eval_released", /*overwrite=*/true);
  } else {
    std::printf("demo: no released model (%s) here: its rows are left out\n", kReleasedModel);
  }
  LogInfo("demo 4/5: exporting the best checkpoint to ONNX and TorchScript");
  RunExportCommand(config, train + "/checkpoints/best.pt", "both", options.out + "/export", /*overwrite=*/true);

  LogInfo("demo 5/5: SLAM (rgbd) with the exported model on a sequence of the unseen world");
  SlamCommandOptions slam;
  slam.sequence = slam_sequence;
  slam.format = "tum";
  slam.model = options.out + "/export/model.onnx";
  slam.mode = "rgbd";
  slam.config = options.slam_config;
  slam.out = options.out + "/slam";
  slam.overwrite = true;
  // The SLAM step runs where a user's SLAM would: in bbc-slam, a process without LibTorch
  // (docs/design.md, "The SLAM side without LibTorch"), when it stands beside bbc. The released
  // model runs the same sequence after the demo's own.
  const std::string self = ExecutablePath();
  const std::string bbc_slam = (std::filesystem::path(self).parent_path() / "bbc-slam").string();
  const auto run_slam = [&](const SlamCommandOptions& run) {
    if (!self.empty() && std::filesystem::is_regular_file(bbc_slam)) {
      std::vector<std::string> args = {bbc_slam, "--threads", std::to_string(cv::getNumThreads())};
      if (ProgressBar::quiet()) args.push_back("--quiet");
      args.insert(args.end(), {"slam", "--sequence", run.sequence, "--format", run.format, "--model", run.model, "--mode",
                               run.mode, "--config", run.config, "--out", run.out, "--overwrite"});
      std::printf("demo: %s slam … --model %s --out %s\n", bbc_slam.c_str(), run.model.c_str(), run.out.c_str());
      std::fflush(stdout);
      const int code = RunProcess(args);
      if (code != 0) BBC_THROW() << "demo 5/5: bbc-slam failed (exit " << code << "; its error is above)";
    } else {
      LogInfo("demo: no bbc-slam beside bbc; the SLAM step runs in this process");
      RunSlamCommand(run);
    }
  };
  run_slam(slam);
  if (has_released) {
    SlamCommandOptions with_released = slam;
    with_released.model = released;
    with_released.out = options.out + "/slam_released";
    run_slam(with_released);
  }
  std::printf("demo: pictures: %s/preview/scene_0000/{preview,overview,trajectory}.png, %s/unseen/*/preview.png, "
              "%s/curves.png, %s/samples/, %s/eval/pictures/\ndemo: SLAM report: %s/slam/report.html (the released model: slam_released/)\n",
              options.out.c_str(), options.out.c_str(), train.c_str(), train.c_str(), options.out.c_str(),
              options.out.c_str());
}

}  // namespace bbc
