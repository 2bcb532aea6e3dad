#include "bench/benchmarks.h"

#include <torch/torch.h>

#include <Eigen/Core>
#include <algorithm>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "common/check.h"
#include "common/config.h"
#include "common/json_io.h"
#include "common/process.h"
#include <opencv2/core/utility.hpp>
#include "bench/reference.h"
#include "common/timer.h"
#include "data/dataset.h"
#include "data/synth_dataset.h"
#include "export/export_model.h"
#include "net/bbcnet.h"
#include "slam_app/pipeline.h"
#include "slam_app/slam_setup.h"
#include "train/project_config.h"

namespace bbc {

Json RunSlamBenchmark(const SlamBenchmarkOptions& o) {
  if (!(o.frames >= 40 && o.paper_frames >= 10)) BBC_THROW() << "bench slam: --frames >= 40 and --paper-frames >= 10";
  std::filesystem::create_directories(o.scratch);
  ProjectConfig world;
  LoadOptions(o.synth_config, {}, world);
  DatasetOptions data;
  data.kind = "tum";
  data.path = synth::WriteSynthSequence(world.synth, o.frames, world.synth.seed + 1, o.scratch + "/sequence");
  const auto sequence = OpenDataset(data);
  const cv::Size size = sequence->Get(0).image.size();
  Json result;
  result["image"] = std::to_string(size.width) + "x" + std::to_string(size.height);
  const SlamOptions base = LoadSlamOptions(o.slam_config, {});
  for (const auto& [name, config_path, frames] :
       {std::tuple<std::string, std::string, int>{"tiny_quarter", o.tiny_config, o.frames / 4},
        {"tiny", o.tiny_config, o.frames},
        {"paper", o.paper_config, o.paper_frames}}) {
    const std::string model_dir = o.scratch + "/model_" + (name == "paper" ? "paper" : "tiny");
    if (!std::filesystem::exists(model_dir + "/model.onnx")) {
      // Freshly initialized weights (speed only), seeded as `bbc export --config` seeds them.
      ProjectConfig config;
      LoadOptions(config_path, {}, config);
      torch::manual_seed(config.train.seed);
      BBCNet model(config.net);
      ExportModel(model, OptionsToYaml(config), "onnx", model_dir);
    }
    SlamOptions options = base;
    options.max_frames = frames;
    // The paper model: keyframes queue for the network (up to 64) and the tracker goes on; the
    // fit and LBA of a keyframe lag behind (the tracker never waits).
    if (name == "paper") options.inference_queue = 64;
    SlamRun run = NetworkRun(model_dir + "/model.onnx", size);
    run.sequence = sequence.get();
    run.out = o.scratch + "/run_" + name;
    run.overwrite = true;
    const double reference_ms = ReferenceWorkloadMs();
    ResetPeakRss();
    const SlamSummary summary = RunSlam(run, options);
    Json row;
    row["frames"] = frames;
    const cv::Size input = run.model->InputSize(size);
    row["network_input"] = std::to_string(input.width) + "x" + std::to_string(input.height);
    row["frames_per_second"] = summary.metrics.at("frames_per_second");
    row["reference_ms"] = reference_ms;
    // Frames processed in the time of one reference workload: comparable across machines.
    row["frames_per_reference"] = summary.metrics.at("frames_per_second").get<double>() * reference_ms / 1e3;
    const double total = summary.metrics.at("timing_s").at("total").get<double>();
    for (const auto& [stage, seconds] : summary.metrics.at("timing_s").items()) {
      row["share"][stage] = seconds.get<double>() / total;
      row["seconds_per_reference"][stage] = seconds.get<double>() * 1e3 / reference_ms;
    }
    row["keyframes"] = summary.keyframes;
    row["inference_queue"] = options.inference_queue;
    // Dense keyframes per second of the whole run, and how often the tracker waited for a full queue.
    row["keyframes_per_second"] = summary.metrics.at("dense_keyframes").get<double>() / total;
    row["inference_queue_full"] = summary.metrics.at("inference_queue_full");
    row["engine"] = run.model->spec().name;
    row["peak_rss_mib"] = PeakRssMiB();
    row["rss_mib"] = summary.metrics.at("rss_mib");
    result[name] = row;
  }
  // The whole SLAM process, as a user runs it: `bbc slam` and `bbc-slam slam` as children on
  // the same frames and model, each one's peak memory from its start (LibTorch loaded or not)
  // to its metrics.
  for (const auto& [key, exe] : {std::pair<std::string, std::string>{"bbc", o.bbc}, {"bbc_slam", o.bbc_slam}}) {
    if (exe.empty() || !std::filesystem::exists(exe)) continue;
    const std::string out = o.scratch + "/process_" + key;
    Timer t;
    const int code = RunProcess({exe, "--quiet", "--threads", std::to_string(cv::getNumThreads()), "slam", "--config",
                                 o.slam_config, "--sequence", data.path, "--model", o.scratch + "/model_tiny/model.onnx",
                                 "--set", "slam.max_frames=" + std::to_string(std::min(o.process_frames, o.frames)),
                                 "--out", out, "--overwrite"});
    if (code != 0) BBC_THROW() << "bench slam: " << exe << " slam failed (exit " << code << ")";
    // The child's own VmHWM (metrics.json): wait4's ru_maxrss would carry this process's
    // high-water mark over the child's exec.
    const double peak = ReadJsonFile(out + "/metrics.json").at("peak_rss_mib").get<double>();
    result["process"][key] = {{"frames", std::min(o.process_frames, o.frames)},
                              {"peak_rss_mib", peak},
                              {"seconds", t.ElapsedSeconds()}};
  }
  if (result.contains("process") && result["process"].contains("bbc") && result["process"].contains("bbc_slam")) {
    result["process"]["bbc_slam_vs_bbc_peak_rss"] =
        result["process"]["bbc_slam"]["peak_rss_mib"].get<double>() / result["process"]["bbc"]["peak_rss_mib"].get<double>();
  }
  // Within the long run: resident memory from a quarter of the sequence to its end (the
  // heap keeps freed memory, so the RSS is the high-water mark so far).
  const Json& rss = result["tiny"]["rss_mib"];
  if (rss.size() >= 4) {
    const Json& a = rss[rss.size() / 4 - 1];
    const Json& b = rss.back();
    result["memory_growth_mib_per_1000_frames"] =
        (b[1].get<double>() - a[1].get<double>()) / (b[0].get<double>() - a[0].get<double>()) * 1000.0;
  }
  return result;
}

}  // namespace bbc
