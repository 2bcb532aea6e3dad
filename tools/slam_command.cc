#include "tools/slam_command.h"

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "common/check.h"
#include "common/config.h"
#include "data/dataset.h"
#include "mapping/pipeline.h"
#include "runtime/predictor.h"
#include "train/project_config.h"

namespace bbc {
namespace {

// configs/slam.yaml: one section, `slam` (kept apart from the training config so that an
// exported model does not carry SLAM settings; docs/design.md, "SLAM integration").
struct SlamConfig {
  SlamOptions slam;
  void Visit(OptionsVisitor& v) { v.Section("slam", slam); }
};

// --camera FILE: the intrinsics of a sequence whose format has none.
struct CameraFile {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  void Visit(OptionsVisitor& v) {
    v.Field("fx", fx);
    v.Field("fy", fy);
    v.Field("cx", cx);
    v.Field("cy", cy);
    v.Field("width", width);
    v.Field("height", height);
  }
};

}  // namespace

void RunSlamCommand(const SlamCommandOptions& o) {
  SlamConfig config;
  std::vector<std::string> overrides = o.overrides;
  if (!o.mode.empty()) overrides.push_back("slam.frontend.mode=" + o.mode);
  LoadOptions(o.config, overrides, VisitFn([&](OptionsVisitor& v) { config.Visit(v); }));
  const std::string invalid = config.slam.Validate();
  if (!invalid.empty()) BBC_THROW() << (o.config.empty() ? std::string("config") : o.config) << ": " << invalid;

  DatasetOptions data;
  data.kind = o.format;
  data.path = o.sequence;
  data.split = "all";
  if (!std::filesystem::exists(o.sequence)) BBC_THROW() << "--sequence " << o.sequence << ": no such file or folder";
  cv::Size camera_size;
  if (!o.camera.empty()) {
    if (!std::filesystem::exists(o.camera)) BBC_THROW() << "--camera " << o.camera << ": no such file";
    CameraFile camera;
    LoadOptions(o.camera, {}, VisitFn([&](OptionsVisitor& v) { camera.Visit(v); }));
    for (const auto& [key, value] : {std::pair<const char*, double>{"fx", camera.fx}, {"fy", camera.fy},
                                     {"cx", camera.cx}, {"cy", camera.cy}, {"width", camera.width},
                                     {"height", camera.height}}) {
      if (!(value > 0)) BBC_THROW() << o.camera << ": " << key << " missing or not > 0";
    }
    camera_size = cv::Size(camera.width, camera.height);
    data.intrinsics = std::to_string(camera.fx) + " " + std::to_string(camera.fy) + " " + std::to_string(camera.cx) +
                      " " + std::to_string(camera.cy);
  }
  const std::string data_invalid = data.Validate();
  if (!data_invalid.empty()) BBC_THROW() << "--format " << o.format << ": " << data_invalid;
  const auto sequence = OpenDataset(data);
  if (sequence->size() == 0) BBC_THROW() << "--sequence " << o.sequence << ": no frames";

  std::shared_ptr<Predictor> predictor(Predictor::Open(o.model));
  // The network runs at its training scale (augment.resize_height of the config it carries).
  const Frame first = sequence->Get(0);
  if (camera_size.area() > 0 && camera_size != first.image.size()) {
    BBC_THROW() << o.camera << ": width x height " << camera_size.width << "x" << camera_size.height
                << " does not match the images (" << first.image.cols << "x" << first.image.rows << ")";
  }
  int height = first.image.rows;
  const auto it = predictor->info().metadata.find("bbc.config");
  if (it != predictor->info().metadata.end()) {
    ProjectConfig trained;
    LoadOptionsFromText(it->second, o.model + " (bbc.config)", {}, trained);
    if (trained.augment.enabled) height = std::min(height, trained.augment.resize_height);
  }
  const int width = static_cast<int>(std::lround(static_cast<double>(first.image.cols) * height / first.image.rows));
  if (width < predictor->info().stride || height < predictor->info().stride) {
    BBC_THROW() << o.model << ": network input " << width << "x" << height << " is smaller than the model's stride "
                << predictor->info().stride;
  }
  SlamRun run;
  run.sequence = sequence.get();
  run.predict = [predictor](int64_t, const cv::Mat& gray, const cv::Mat& sparse) {
    return predictor->Predict(gray, sparse);
  };
  run.network_size = cv::Size(width, height);
  const std::string mesh = o.sequence + "/mesh.ply";
  if (std::filesystem::is_regular_file(mesh)) run.ground_truth_mesh = mesh;
  run.out = o.out;
  run.overwrite = o.overwrite;
  run.model_name = o.model;
  const SlamSummary summary = RunSlam(run, config.slam);
  std::printf("%s\nslam: %d frames, %d keyframes -> %s/report.html\n", summary.table.c_str(), summary.frames,
              summary.keyframes, summary.out.c_str());
}

void AddSlamCommand(CLI::App& app, std::function<void()>& run) {
  CLI::App* cmd = app.add_subcommand("slam", "Run the SLAM integration demo on a sequence: trajectory, dense "
                                            "depths, TSDF mesh, metrics and report.html");
  auto options = std::make_shared<SlamCommandOptions>();
  cmd->add_option("--sequence", options->sequence, "Sequence folder or file")->required();
  cmd->add_option("--format", options->format, "tum, euroc, scannet-sens, scannet-frames or native")
      ->capture_default_str();
  cmd->add_option("--model", options->model, "Exported model (model.onnx or model.pt)")->required();
  cmd->add_option("--mode", options->mode, "rgbd or gt-pose (mono is not built yet); default: the config's");
  cmd->add_option("--camera", options->camera, "YAML with fx, fy, cx, cy, width, height");
  cmd->add_option("--config", options->config, "SLAM config (section slam)")->capture_default_str();
  cmd->add_option("--set", options->overrides, "Override a config key, e.g. --set slam.optimizer.window=6")
      ->type_name("KEY=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--out", options->out, "Output folder")->required();
  cmd->add_flag("--overwrite", options->overwrite, "Replace an existing output folder");
  cmd->callback([&run, options] { run = [options] { RunSlamCommand(*options); }; });
}

}  // namespace bbc
