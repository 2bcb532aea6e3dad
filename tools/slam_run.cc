#include "tools/slam_run.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>

#include "common/camera.h"
#include "common/check.h"
#include "common/config.h"
#include "common/file_util.h"
#include "data/dataset.h"
#include "slam_app/pipeline.h"
#include "slam_app/slam_setup.h"
#include "tools/cli_support.h"

namespace bbc {

void RunSlamCommand(const SlamCommandOptions& given) {
  SlamCommandOptions o = given;
  o.config = ShippedConfigPath(o.config);  // configs/slam.yaml from any working directory
  if (o.model.empty()) o.model = ReleasedModelPath();
  CheckOutputApartFromInputs("--out", o.out, {{"--sequence", o.sequence}, {"--model", o.model}, {"--config", o.config},
                                              {"--camera", o.camera}});
  std::vector<std::string> overrides = o.overrides;
  if (!o.mode.empty()) overrides.push_back("slam.frontend.mode=" + o.mode);
  const SlamOptions options = LoadSlamOptions(o.config, overrides);

  DatasetOptions data;
  data.kind = o.format;
  data.path = o.sequence;
  data.split = "all";
  if (!std::filesystem::exists(o.sequence)) BBC_THROW() << "--sequence " << o.sequence << ": no such file or folder";
  cv::Size camera_size;
  if (!o.camera.empty()) {
    if (!std::filesystem::exists(o.camera)) BBC_THROW() << "--camera " << o.camera << ": no such file";
    const CameraFile camera = ReadCameraFile(o.camera);
    if (camera.depth_scale > 0 && (o.format != "tum" || !std::filesystem::is_directory(o.sequence))) {
      BBC_THROW() << o.camera << ": depth_scale is for TUM folders, --format tum ("
                  << (o.format == "tum" || o.format == "rosbag" ? std::string("a bag's depth carries its unit")
                                                                 : o.format + " carries its own")
                  << ")";
    }
    data.depth_scale = camera.depth_scale;
    camera_size = cv::Size(camera.camera.width(), camera.camera.height());
    data.intrinsics = {camera.camera.fx(), camera.camera.fy(), camera.camera.cx(), camera.camera.cy()};
  }
  const std::string data_invalid = data.Validate();
  if (!data_invalid.empty()) BBC_THROW() << "--format " << o.format << ": " << InSection("data", data_invalid);
  const auto sequence = OpenDataset(data);
  if (sequence->size() == 0) BBC_THROW() << "--sequence " << o.sequence << ": no frames";

  const Frame first = sequence->Get(0);
  if (camera_size.area() > 0 && camera_size != first.image.size()) {
    BBC_THROW() << o.camera << ": width x height " << camera_size.width << "x" << camera_size.height
                << " does not match the images (" << first.image.cols << "x" << first.image.rows << ")";
  }
  SlamRun run = NetworkRun(o.model, first.image.size(), o.engine);
  run.sequence = sequence.get();
  run.ground_truth_mesh = GroundTruthMeshOf(o.sequence);
  run.out = o.out;
  run.overwrite = o.overwrite;
  const SlamSummary summary = RunSlam(run, options);
  std::printf("%s\nslam: %d frames, %d keyframes -> %s/report.html\n", summary.table.c_str(), summary.frames,
              summary.keyframes, summary.out.c_str());
}

void AddSlamCommand(CLI::App& app, std::function<void()>& run) {
  CLI::App* cmd = app.add_subcommand("slam", "Run the SLAM integration demo on a sequence: trajectory, dense "
                                            "depths, TSDF mesh, metrics and report.html");
  auto options = std::make_shared<SlamCommandOptions>();
  cmd->add_option("--sequence", options->sequence, "Sequence folder or file")->required();
  cmd->add_option("--format", options->format, "tum, euroc, rosbag, scannet-sens, scannet-frames or native (a .bag file given as tum is read as rosbag)")
      ->capture_default_str();
  cmd->add_option("--model", options->model,
                  std::string("Exported model (model.onnx or model.pt); default: the released model ") + kReleasedModel);
  AddEngineOption(cmd, options->engine);
  cmd->add_option("--mode", options->mode, "mono, rgbd or gt-pose; default: the config's");
  cmd->add_option("--camera", options->camera, "YAML with fx, fy, cx, cy, width, height [, depth_scale (tum: PNG units per metre)]");
  cmd->add_option("--config", options->config, "SLAM config (section slam)")->capture_default_str();
  AddOverrideOption(cmd, "--set", options->overrides, "Override a config key, e.g. --set slam.optimizer.window=6");
  cmd->add_option("--out", options->out, "Output folder")->required();
  cmd->add_flag("--overwrite", options->overwrite, "Replace an existing output folder");
  cmd->callback([&run, options] { run = [options] { RunSlamCommand(*options); }; });
}


}  // namespace bbc
